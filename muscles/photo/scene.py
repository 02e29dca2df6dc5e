"""Animate a portrait photograph with FAPs: the paper's experiment (its Figure 3) for any picture.

The pieces: `photo_face` (the file: image + 2-D feature points), `photo_mesh` (the wireframe with split
lip and lid lines and still image borders), `photo_groups` (the regions the knowledge rules name),
`photo_rigging` (the project's rig adapted to a picture), `photo_deform` (the project's deformer plus a
picture's rules and guards), `photo_render` (the textured render), `photo_fit` (points from anchors),
`photo_cli` (the command line). This module joins them and is the one to import:

* `photo_face_mesh(face)` turns a photo face into a `muscles.faces.mesh.FaceMesh` lying in the plane z = 0
  (x to the face's left = image right, y up, in pixels), so the project's own rig (`build_rig`) and
  deformer (`Deformer`) animate it exactly as they animate the 3-D head: same formulas, same rules;
* `photo_scene(path)` gives the file, its FaceMesh, rig and `PhotoDeformer` together;
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from codec.errors import FbaError
from codec.faps import N_FAPS
from muscles.faces.mesh import FaceMesh
from muscles.photo.deform import Clamp, PhotoClampWarning, PhotoDeformer
from muscles.photo.face import HIDDEN_POINTS, PhotoFace, PhotoFaceError, load_photo_face
from muscles.photo.groups import build_groups
from muscles.photo.mesh import CAVITY_DEPTH, EYEBALL_DEPTH, PhotoMesh, build_mesh, to_image, to_model
from muscles.photo.rigging import photo_rig, rig_tweaks
from muscles.rig import Rig

__all__ = [
    "Clamp", "PhotoClampWarning", "PhotoDeformer", "PhotoScene", "PhotoTexture",
    "photo_face_mesh", "photo_rig", "photo_scene", "pose_vector", "rig_tweaks", "to_image",
    "to_model",
]  # fmt: skip


def _sample_colours(image: np.ndarray, xy: np.ndarray) -> np.ndarray:
    h, w = image.shape[:2]
    ix = np.clip(np.round(xy[:, 0]).astype(int), 0, w - 1)
    iy = np.clip(np.round(xy[:, 1]).astype(int), 0, h - 1)
    return image[iy, ix].astype(np.uint8)


@dataclass
class PhotoTexture:
    """How to draw a photo FaceMesh textured: the picture plus one white row (the mouth interior's texel),
    per-vertex texture coordinates, and per-vertex colours that modulate the texture (white on the photo,
    dark red to near black inside the mouth)."""

    image: np.ndarray  # (H + 1, W, 3) uint8
    tcoords: np.ndarray  # (N, 2) u right, v up, 0..1
    colors: np.ndarray  # (N, 3) uint8


def photo_face_mesh(face: PhotoFace, mesh: PhotoMesh | None = None) -> FaceMesh:
    """The photo face as a FaceMesh (z = 0 plane, pixels) with the groups the rig's rules name.

    Its first vertices are the wireframe's; then come three rows of the mouth interior (upper rim, middle,
    lower rim) at a small depth behind the picture, which `PhotoDeformer` keeps between the two lip rims,
    so an opened mouth shows a cavity in any renderer that draws the mesh. Extra attributes: ``photo`` (the
    PhotoFace), ``photo_mesh`` (the wireframe in image pixels), ``cavity`` (the three rows' vertex ids),
    ``texture`` (a PhotoTexture).
    """
    from muscles.photo.render import CAVITY_DEEP, CAVITY_RIM  # noqa: PLC0415

    mesh = mesh or build_mesh(face)
    es0 = face.fapu().ES * 1024.0
    groups = build_groups(mesh, face.points, es0)
    missing = {k: "hidden in a frontal photograph" for k in HIDDEN_POINTS}
    missing["7.1"] = "a photograph has no head pivot"
    name = f"photo:{face.source.stem}" if face.source is not None else "photo"
    n = mesh.n_points
    s = len(mesh.seam_upper)
    rows = [np.arange(n + i * s, n + (i + 1) * s) for i in range(3)]
    seam_xy = mesh.points[mesh.seam_upper]
    cav_pts = to_model(np.vstack([seam_xy, seam_xy, seam_xy]))
    cav_pts[:, 2] = CAVITY_DEPTH
    cav_tri = []
    for top, bottom in ((rows[0], rows[1]), (rows[1], rows[2])):
        for i in range(s - 1):
            cav_tri.append([top[i], bottom[i], top[i + 1]])
            cav_tri.append([top[i + 1], bottom[i], bottom[i + 1]])
    image = face.image()
    h, w = image.shape[:2]
    colours = _sample_colours(image, mesh.points)
    cav_col = np.vstack([np.tile(CAVITY_RIM, (s, 1)), np.tile(CAVITY_DEEP, (s, 1)), np.tile(CAVITY_RIM, (s, 1))])
    photo_pts = to_model(mesh.points)
    for ids in mesh.eyeballs.values():
        photo_pts[ids, 2] = EYEBALL_DEPTH
    fm = FaceMesh(
        points=np.vstack([photo_pts, cav_pts]),
        triangles=np.vstack([mesh.triangles, np.asarray(cav_tri, dtype=np.int64)]),
        colors=np.vstack([colours, cav_col]).astype(np.uint8),
        groups={**groups, "mouth_cavity": np.concatenate(rows).astype(np.int64)},
        feature_points=dict(mesh.feature_points),
        virtual_points={},
        missing=missing,
        name=name,
        pivots={},
    )
    # the texture: the photo with one white row below it; the cavity's vertices sample that row
    tex = np.vstack([image, np.full((1, w, 3), 255, dtype=np.uint8)])
    tc = np.column_stack([(mesh.points[:, 0] + 0.5) / w, 1.0 - (mesh.points[:, 1] + 0.5) / (h + 1)])
    tc_cav = np.column_stack([np.full(3 * s, 0.5), np.full(3 * s, 0.5 / (h + 1))])
    white = np.full((n, 3), 255, dtype=np.uint8)
    fm.photo = face  # type: ignore[attr-defined]
    fm.photo_mesh = mesh  # type: ignore[attr-defined]
    fm.cavity = tuple(rows)  # type: ignore[attr-defined]
    from muscles.photo.render import PhotoRenderer  # noqa: PLC0415

    fm.renderer_class = PhotoRenderer  # type: ignore[attr-defined]
    fm.deformer_class = PhotoDeformer  # type: ignore[attr-defined]  (for a scene that rebuilds its deformer)
    fm.texture = PhotoTexture(tex, np.vstack([tc, tc_cav]), np.vstack([white, cav_col]).astype(np.uint8))  # type: ignore[attr-defined]
    return fm


@dataclass
class PhotoScene:
    """Everything needed to animate one photo face: the file, its FaceMesh, rig and deformer."""

    photo: PhotoFace
    face: FaceMesh
    rig: Rig
    deformer: PhotoDeformer

    def image_points(self, faps: np.ndarray) -> np.ndarray:
        """The wireframe's vertices (not the mouth interior) in image pixels for a FAP vector."""
        return to_image(self.deformer.deform(faps))[: self.deformer.n_photo]


def photo_scene(face: "PhotoFace | str | Path") -> PhotoScene:
    photo = face if isinstance(face, PhotoFace) else load_photo_face(face)
    fm = photo_face_mesh(photo)
    rig = photo_rig(fm)
    return PhotoScene(photo, fm, rig, PhotoDeformer(fm, rig))


def pose_vector(scene: PhotoScene, name: str) -> np.ndarray:
    """A named pose: the photo's own poses first, then the library's expressions and visemes, then 'neutral'."""
    own = scene.photo.pose_vector(name)
    if own is not None:
        return own
    if name == "neutral":
        return np.zeros(N_FAPS, dtype=np.int64)
    from codec.highlevel import expression, viseme  # noqa: PLC0415

    for kind, lookup in (("expression", expression), ("viseme", viseme)):
        try:
            number = lookup(name).number
        except KeyError:
            continue
        try:
            from muscles.resolve import default_library  # noqa: PLC0415
        except ImportError as e:
            raise PhotoFaceError(f"pose {name!r}: the expression library is not available ({e})") from None
        try:
            lib = default_library()
        except FbaError as e:
            raise PhotoFaceError(f"pose {name!r}: the expression library cannot be loaded: {e}") from None
        vec = lib.expression(number) if kind == "expression" else lib.viseme(number)
        return np.rint(np.asarray(vec, dtype=np.float64)).astype(np.int64)
    known = ", ".join(sorted(set(scene.photo.poses) | {"neutral"}))
    raise PhotoFaceError(
        f"pose {name!r}: not a pose of this photo face ({known}), nor an expression or viseme of the library"
    )
