"""The scene the window shows: a face, its rig, the deformer and the expression/viseme library.

This is the editor's one adapter onto `muscles/` (no Qt here): the window asks the scene for the
resolved FAP vector of a pose and for the deformed points, and never calls `muscles` itself. If a
part of the muscles API is not importable, the scene says so in `missing` and degrades visibly
(neutral face, high-level FAPs ignored) rather than pretending.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from codec.faps import N_FAPS
from codec.fapu import Fapu
from editor.pose import PoseState


@dataclass
class Scene:
    face: object  # muscles.faces.mesh.FaceMesh
    rig: object | None = None  # muscles.rig.Rig
    deformer: object | None = None  # muscles.deform.Deformer
    library: object | None = None  # muscles.resolve.Library
    missing: list[str] = field(default_factory=list)

    @property
    def fapu(self) -> Fapu | None:
        fapu = getattr(self.rig, "fapu", None)
        if isinstance(fapu, Fapu):
            return fapu
        try:
            return Fapu.from_feature_points(self.face.fp_positions())
        except (ValueError, KeyError):
            return None

    def resolve(self, state: PoseState) -> np.ndarray:
        """The low-level FAP vector the face shows for this pose (viseme and expression folded in)."""
        low = np.asarray(state.values, dtype=np.float64)
        if self.library is None:
            return low.copy()
        from muscles.resolve import resolve_pose

        vis, expr = state.viseme, state.expression
        # init_face matters between frames (it resets held values); a single pose has none to reset
        out = resolve_pose(low, viseme=(vis[0], vis[1], vis[2]), expression=(expr[0], expr[1], expr[2], expr[3]),
                           library=self.library)
        return np.asarray(out, dtype=np.float64).reshape(N_FAPS)

    def contributions(self, state: PoseState) -> np.ndarray:
        """What the viseme and expression add to each low-level FAP (resolved minus the sliders)."""
        return self.resolve(state) - np.asarray(state.values, dtype=np.float64)

    def deform(self, resolved68: np.ndarray) -> np.ndarray:
        if self.deformer is None:
            return np.asarray(self.face.points, dtype=np.float64).copy()
        return np.asarray(self.deformer.deform(resolved68), dtype=np.float64)

    def rebuild_deformer(self) -> None:
        if self.rig is None:
            self.deformer = None
            return
        from muscles.deform import Deformer

        # a photo face carries its own deformer class (the flat picture's extra rules)
        self.deformer = getattr(self.face, "deformer_class", Deformer)(self.face, self.rig)
        self.deformer.warm_up()  # the compiled steps now, not on the first slider move


def load_scene(face_path: "str | os.PathLike[str] | None" = None, rig_path: "str | os.PathLike[str] | None" = None,
               library_path: "str | os.PathLike[str] | None" = None) -> Scene:
    """A face (default: the default head), its rig (default: the committed rig for the default face, or
    one built for another face from the default rig as template), its deformer and the library."""
    from muscles.faces.ict import named_face
    from muscles.faces.mesh import load_face
    from muscles.rig_build import build_rig, named_face_rig
    from muscles.rig_file import load_rig

    named = named_face(face_path)  # a downloadable face by name ("ict-facekit")
    face = named if named is not None else load_face(face_path)
    if rig_path is not None:
        rig = load_rig(rig_path)
    elif face_path is None:
        rig = _default_rig(face)
        if rig.n_vertices != face.n_vertices:  # a committed rig older than the committed face
            rig = build_rig(face)
    elif named is not None:
        rig = named_face_rig(face, str(face_path))  # from its own points, as `--face NAME` does
    else:
        rig = build_rig(face, template=_default_rig(face), face_ref=str(face_path))
    check_rig_fits(face, rig, str(rig_path or "rig"))
    scene = Scene(face, rig)
    scene.rebuild_deformer()
    scene.library = _load_library(library_path, scene.missing)
    return scene


def check_rig_fits(face, rig, where: str) -> None:
    """A rig made for another mesh would move the wrong vertices: refuse it with both counts."""
    if rig.n_vertices != face.n_vertices:
        raise ValueError(f"{where}: rig is for a face of {rig.n_vertices} vertices, this face has {face.n_vertices}")


def _load_library(path, missing: list[str]):
    try:
        from muscles import resolve as resolve_mod
    except ImportError as e:
        missing.append(f"muscles.resolve ({e}): viseme and expression are not applied")
        return None
    from codec.errors import FbaError

    try:
        if path is not None:
            vis, expr = path
            return resolve_mod.load_library(vis, expr)
        return resolve_mod.default_library()
    except FbaError as e:
        missing.append(f"viseme/expression library ({e}): viseme and expression are not applied")
        return None


def _default_rig(face):
    """The committed default rig, or, where none is committed, the one `build_rig` derives for the face
    from the default layout (what the committed rig is made from)."""
    from muscles.rig import DEFAULT_RIG_PATH
    from muscles.rig_build import build_rig
    from muscles.rig_file import default_rig

    if DEFAULT_RIG_PATH.is_file():
        return default_rig()
    return build_rig(face)
