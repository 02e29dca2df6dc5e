"""Animate a portrait photograph with FAPs: the paper's experiment (its Figure 3) for any picture.

The pieces: `photo_face` (the file: image + 2-D feature points), `photo_mesh` (the wireframe with a
split lip line and still image borders), `photo_groups` (the regions the knowledge rules name),
`photo_render` (the textured warp through pyvista, with a dark mouth interior). This module joins them:

* `photo_face_mesh(face)` turns a photo face into a `muscles.face.FaceMesh` lying in the plane z = 0
  (x to the face's left = image right, y up, in pixels), so the project's own rig (`build_rig`) and
  deformer (`Deformer`) animate it exactly as they animate the 3-D head: same formulas, same rules;
* `PhotoDeformer` adds what only a flat picture needs: the lips never pass through each other, and a
  frame that would fold the picture over itself (a triangle with negative area) is scaled back to the
  largest fraction that keeps every triangle the right way round; it says so (`last_clamp`).
* `render_cli(args)` is what `fba render --photo PHOTOFACE.json --pose joy OUT.png` calls.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codec.errors import FbaError
from codec.faps import N_FAPS, fap, fap_name
from muscles.deform import Deformer
from muscles.face import FaceMesh
from muscles.photo_face import HIDDEN_POINTS, PhotoFace, PhotoFaceError, load_photo_face
from muscles.photo_groups import build_groups
from muscles.photo_mesh import PhotoMesh, build_mesh
from muscles.rig import Rig, build_rig

#: Depth of the mouth interior behind the picture (pixels): hidden while the lips touch.
CAVITY_DEPTH = -0.5
#: Depth of the eyes: the lids (at 0) slide over them when they close.
EYEBALL_DEPTH = -0.25
#: A triangle may shrink to this fraction of its neutral area before a frame is scaled back.
MIN_AREA_FRACTION = 0.02


class PhotoClampWarning(UserWarning):
    """A frame was scaled back because it would have folded the photo over itself."""


def to_model(xy: np.ndarray) -> np.ndarray:
    """Image pixels (x right, y down) -> the standard's axes in the plane z = 0 (x = face's left, y up)."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    return np.column_stack([xy[:, 0], -xy[:, 1], np.zeros(len(xy))])


def to_image(xyz: np.ndarray) -> np.ndarray:
    xyz = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    return np.column_stack([xyz[:, 0], -xyz[:, 1]])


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
    from muscles.photo_render import CAVITY_DEEP, CAVITY_RIM  # noqa: PLC0415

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
    from muscles.photo_render import PhotoRenderer  # noqa: PLC0415

    fm.renderer_class = PhotoRenderer  # type: ignore[attr-defined]
    fm.texture = PhotoTexture(tex, np.vstack([tc, tc_cav]), np.vstack([white, cav_col]).astype(np.uint8))  # type: ignore[attr-defined]
    return fm


#: The mouth corners on a photograph: one parallel muscle per corner, driven by the inner and the outer
#: corner FAPs (inner FAPs: share 1 - λ, outer: share λ, λ = where a vertex lies between the inner and the
#: outer lip contour, 1 on the skin). name -> (point, inner FAPs, outer FAPs, inner contour, outer contour).
CORNERS = {
    "photo_corner_l": ("8.3", (6, 12), (53, 59)),
    "photo_corner_r": ("8.4", (7, 13), (54, 60)),
}
CORNER_FAPS = frozenset(f for _, inner, outer in CORNERS.values() for f in inner + outer)
#: Corner radius as a fraction of MW0: the smile's pull reaches the cheek, not the ear.
CORNER_SIZE = 0.45
#: Inner and outer lip FAPs that are one visible contour on a photograph (4..13 with 51..60).
LIP_TWINS = {4: 51, 5: 52, 6: 53, 7: 54, 8: 55, 9: 56, 10: 57, 11: 58, 12: 59, 13: 60}


def couple_lips(f: np.ndarray) -> np.ndarray:
    """A zero inner lip FAP takes its outer twin's value, and the other way round.

    Why: on a photograph the inner and outer lip contours are a pixel or two apart at the corners, so
    moving one without the other folds the picture within a few units; Xface applies the same fill-in
    (spec §1, non-normative). A FAP's own feature point still moves by exactly value × FAPU: its twin's
    share there is 0.
    """
    out = f.copy()
    for a, b in LIP_TWINS.items():
        if out[a - 1] == 0:
            out[a - 1] = f[b - 1]
        elif out[b - 1] == 0:
            out[b - 1] = f[a - 1]
    return out


#: Muscles that act on one side of the lip line only. A photograph's side is the wireframe's `lowerness`
#: (0 above the lip line, 1 below, blended beside the corners), so the jaw never drags the cheeks above
#: the mouth and the band beside each corner stretches smoothly instead of shearing.
SIDES = {"jaw": "lower", "chin": "lower", "mouth_lower": "lower", "push_lower_lip": "lower",
         "mouth_upper": "upper", "push_upper_lip": "upper"}  # fmt: skip
#: How far from each lip corner the jaw's pull reaches its full strength (fraction of MW0).
JAW_TAPER = 0.3
INNER_CONTOUR = ("2.5", "2.7", "2.2", "2.6", "2.4", "2.8", "2.3", "2.9", "2.5")
OUTER_CONTOUR = ("8.4", "8.6", "8.9", "8.1", "8.10", "8.5", "8.3", "8.7", "8.2", "8.8", "8.4")


def rig_tweaks(fm: FaceMesh, rig: Rig) -> dict[str, dict[str, float]]:
    """The photo file's ``rig`` entry for a tuned rig: each FAP whose parallel muscle's radius was changed."""
    from muscles.rig import ParallelMuscle  # noqa: PLC0415

    base = {m.name: m for m in photo_rig(fm, tweaks=False).muscles}
    out: dict[str, dict[str, float]] = {}
    for m in rig.muscles:
        b = base.get(m.name)
        if isinstance(m, ParallelMuscle) and isinstance(b, ParallelMuscle) and abs(m.radius - b.radius) > 1e-9:
            for f in m.faps:
                out[fap_name(f)] = {"R": round(float(m.radius), 3)}
    return out


def photo_rig(fm: FaceMesh, tweaks: bool = True) -> Rig:
    """The default rig layout fitted to the photo's feature points, adapted to a flat picture, plus tweaks.

    Why the corners change: the layout's mouth is two orbicular muscles around one fitted ellipse; on a
    smiling or flat-lipped photograph that ellipse is long and thin, so a corner FAP's weight falls from
    1 to 0 within a few pixels above the corner and the cheek shears. On a photo the corners are parallel
    muscles (round reach of CORNER_SIZE × MW0) and the orbicular halves keep the mid-lip FAPs.
    """
    from codec.faps import fap  # noqa: PLC0415
    from muscles.rig import Control, ParallelMuscle, Rules  # noqa: PLC0415

    rig = build_rig(fm, face_ref=fm.name)
    for m in rig.muscles:
        if m.kind == "orbicular" and m.name.startswith("mouth_"):
            m.half = "all"  # the side comes from the wireframe's lowerness (SIDES), not the fitted ellipse
            _enclose_controls(m, fm)
            m.controls = [Control(c.point, [f for f in c.faps if f not in CORNER_FAPS]) for c in m.controls]
            m.inner = [Control(c.point, [f for f in c.faps if f not in CORNER_FAPS]) for c in m.inner]
    mw0 = rig.fapu.MW * 1024.0
    for name, (point, inner, outer) in CORNERS.items():
        if point in fm.feature_points:
            rig.muscles.append(
                ParallelMuscle(name, point, CORNER_SIZE * mw0, list(inner + outer), Rules(), unit="MW")
            )
    for key, t in (fm.photo.rig if tweaks else {}).items():
        number = fap(key).number
        for m in rig.muscles:
            if number in m.all_faps() and "R" in t and isinstance(m, ParallelMuscle):
                m.radius = float(t["R"])
    return rig


def _enclose_controls(m, fm: FaceMesh) -> None:
    """Grow a fitted lip ellipse until every control point lies on or inside it.

    A smiling or asymmetric mouth is no ellipse: the least-squares fit leaves some lip points just outside,
    where the orbicular falloff has already begun, and those points would move less than their FAP asks.
    """
    from muscles.model import ellipse_distance, rotation_2d, to_frame  # noqa: PLC0415

    ids = [fm.feature_points[c.point] for c in m.controls if c.point in fm.feature_points]
    if not ids:
        return
    xy = to_frame(fm.points[ids], m.centre, m.frame)[:, :2] @ rotation_2d(m.angle)
    worst = float(ellipse_distance(xy[:, 0], xy[:, 1], m.a, m.b).max())
    if worst > 1.0:
        grow = np.sqrt(worst) * 1.001
        m.a, m.b = m.a * grow, m.b * grow


@dataclass
class Clamp:
    """What the last frame's guards did, so that the caller can say so.

    faps: FAP number -> (asked, used) for values beyond the range in which that FAP alone keeps every
    triangle the right way round (`PhotoDeformer.safe_range`); scale: the fraction of the remaining
    displacement kept when the FAPs together would still fold the picture; lips_met: seam positions where
    the lower lip would have passed above the upper one and the two were made to meet.
    """

    scale: float = 1.0
    lips_met: int = 0
    faps: dict[int, tuple[float, float]] = field(default_factory=dict)

    @property
    def clamped(self) -> bool:
        return self.scale < 1.0 or bool(self.faps)

    def message(self) -> str:
        parts = [f"FAP {k} {fap_name(k)} {a:g} -> {u:.0f}" for k, (a, u) in sorted(self.faps.items())]
        if self.scale < 1.0:
            parts.append(f"the whole displacement shown at {self.scale:.0%}")
        return "photo face: clamped so the picture does not fold over itself: " + "; ".join(parts)


def first_crossing(A0: np.ndarray, B: np.ndarray, C: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Per triangle, the smallest s > 0 with A0 + s·B + s²·C = target (inf where the area never gets there)."""
    c0 = A0 - target  # > 0 for a healthy neutral triangle
    out = np.full(len(A0), np.inf)
    lin = np.abs(C) < 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        s_lin = np.where(B < 0, -c0 / B, np.inf)
        disc = B * B - 4.0 * C * c0
        sq = np.sqrt(np.maximum(disc, 0.0))
        r1 = (-B - sq) / (2.0 * C)
        r2 = (-B + sq) / (2.0 * C)
    r1 = np.where((disc >= 0) & (r1 > 0), r1, np.inf)
    r2 = np.where((disc >= 0) & (r2 > 0), r2, np.inf)
    out = np.where(lin, s_lin, np.minimum(r1, r2))
    return np.where(out > 0, out, np.inf)


class PhotoDeformer(Deformer):
    """The project's Deformer on a photo face, plus the two rules a flat picture needs (see module doc)."""

    def __init__(self, face: FaceMesh, rig: Rig) -> None:
        super().__init__(face, rig)
        pm: PhotoMesh = face.photo_mesh
        self.seam_upper = pm.seam_upper
        self.seam_lower = pm.seam_lower
        self.seam_normal = np.column_stack([pm.seam_normal[:, 0], -pm.seam_normal[:, 1]])  # model axes
        self.triangles = np.asarray(pm.triangles)  # the picture's triangles (the cavity may be flat)
        self.n_photo = pm.n_points
        self.cavity = face.cavity
        self.frame_listeners: list = []  # called with the new points after each frame
        self.last_clamp = Clamp(1.0, 0)
        self.warn = False  # the CLI turns this on: a clamped still says so on stderr

    def _muscle_weights(self, m):
        if m.name not in CORNERS:
            n_photo = self.face.photo_mesh.n_points
            contribs = super()._muscle_weights(m)
            for c in contribs:  # the mouth interior is placed between the lips, not moved by muscles
                keep = c.idx < n_photo
                c.idx, c.w = c.idx[keep], c.w[keep]
            side = SIDES.get(m.name)
            if side is not None:
                s = self.face.photo_mesh.lowerness
                for c in contribs:
                    c.w = c.w * (s[c.idx] if side == "lower" else 1.0 - s[c.idx])
            if m.name == "jaw":
                taper = self._corner_taper()
                for c in contribs:
                    c.w = c.w * taper[c.idx]
            return contribs
        from muscles.deform import _Contribution  # noqa: PLC0415
        from muscles.model import parallel_falloff  # noqa: PLC0415

        _, inner, outer = CORNERS[m.name]
        p = self.points0
        # distance from the corner segment (outer corner to inner corner): both corners get weight 1
        inner_fp = "2.4" if m.point == "8.3" else "2.5"
        seg = [self.rig.fp_position(m.point, p)[:2]]
        if inner_fp in self.rig.feature_points:
            seg.append(self.rig.fp_position(inner_fp, p)[:2])
        from muscles.photo_groups import polyline_distance  # noqa: PLC0415

        d = polyline_distance(p[:, :2], np.array(seg))
        d[self.face.photo_mesh.n_points :] = np.inf  # not the mouth interior
        idx = np.nonzero(d < m.radius)[0]
        w = self._rules(parallel_falloff(d[idx], m.radius), m.rules, idx)
        lam = self._outer_share(idx)
        fps = self.rig.feature_points
        if inner_fp in fps and fps.get(m.point) == fps[inner_fp]:
            lam[idx == fps[inner_fp]] = 0.5  # one vertex for both corners: the two FAPs share it (see couple_lips)
        out = [_Contribution(f, idx, w * (1.0 - lam)) for f in inner]
        out += [_Contribution(f, idx, w * lam) for f in outer]
        return out

    def _rules(self, w: np.ndarray, rules, idx: np.ndarray) -> np.ndarray:
        """The rig's knowledge rules on a corner muscle's weights, through the Deformer's own rule code."""
        if hasattr(self, "_apply_rules"):
            return self._apply_rules(w, rules, idx)
        return w * self._rule_factor(rules, idx)  # older Deformer

    def _check_support(self) -> None:
        """As the Deformer's, but a lip FAP counts its twin's share too: `couple_lips` moves them together."""
        super()._check_support()
        sup = set(self.supported_faps)
        twins = {**LIP_TWINS, **{b: a for a, b in LIP_TWINS.items()}}
        for n in list(self.unsupported_faps):
            if n not in twins:
                continue
            fp = fap(n).feature_point
            if fp not in self.rig.feature_points:
                continue
            v = self.rig.feature_points[fp]
            total = sum(float(c.w[c.idx == v].sum()) for cs in self._contrib.values() for c in cs
                        if c.fap in (n, twins[n]))  # fmt: skip
            if abs(total - 1.0) <= 0.02:
                sup.add(n)
                del self.unsupported_faps[n]
        self.supported_faps = frozenset(sup)

    def _corner_taper(self) -> np.ndarray:
        """The jaw opens the mouth from its middle: 0 at the lip corners, 1 from JAW_TAPER × MW0 away."""
        from muscles.model import parallel_falloff  # noqa: PLC0415

        p = self.points0
        r = JAW_TAPER * self.rig.fapu.MW * 1024.0
        d = np.full(self.n, np.inf)
        for k in ("2.4", "2.5"):
            if k in self.rig.feature_points:
                d = np.minimum(d, np.linalg.norm(p - self.rig.fp_position(k, p), axis=1))
        return 1.0 - parallel_falloff(np.minimum(d, r), r)

    def _outer_share(self, idx: np.ndarray) -> np.ndarray:
        """λ per vertex: 0 on the inner lip contour, 1 on the outer one and on all skin beyond the lips."""
        from muscles.photo_groups import polyline_distance  # noqa: PLC0415

        lips = np.zeros(self.n, dtype=bool)
        for g in ("upper_lip", "lower_lip"):
            lips |= self.mask(g)
        lam = np.ones(len(idx))
        inside = lips[idx]
        photo = self.face.photo
        pts = {k: np.asarray(v, dtype=np.float64) for k, v in photo.points.items()}
        line_in = np.array([pts[k] for k in INNER_CONTOUR if k in pts])
        line_out = np.array([pts[k] for k in OUTER_CONTOUR if k in pts])
        if inside.any() and len(line_in) >= 2 and len(line_out) >= 2:
            q = to_image(self.points0[idx[inside]])
            d_in = polyline_distance(q, line_in)
            d_out = polyline_distance(q, line_out)
            lam[inside] = d_in / np.maximum(d_in + d_out, 1e-12)
        return lam

    def deform(self, faps: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        f = np.asarray(faps, dtype=np.float64)
        if f.shape != (N_FAPS,):
            raise ValueError(f"a FAP vector has {N_FAPS} values, got shape {f.shape}")
        f, limited = self._limit_faps(f)
        pts = super().deform(couple_lips(f))
        pts[:, 2] = 0.0  # a photograph stays flat (depth FAPs have no picture to show)
        met = self._lips_meet(pts)
        self._lids_over_eyes(pts)
        pts, scale = self._unfold(pts)
        self._place_cavity(pts)
        self.last_clamp = Clamp(scale, met, limited)
        for listener in self.frame_listeners:
            listener(pts)
        if self.last_clamp.clamped and self.warn:
            warnings.warn(self.last_clamp.message(), PhotoClampWarning, stacklevel=2)
        if out is not None:
            out[...] = pts
            return out
        return pts

    def _lids_over_eyes(self, pts: np.ndarray) -> None:
        """A closing lid slides over the eye, which stays; an opening lid takes the eye's edge with it.

        The eye's side of each split lid margin stays put while the lid moves towards the eye (so the lid's
        skin covers it, drawn in front), and follows the lid when it moves away (so no gap opens).
        """
        pm = self.face.photo_mesh
        for lid, ball, normal in pm.lid_lines:
            n3 = np.column_stack([normal[:, 0], -normal[:, 1]])  # towards the eye, model axes
            toward = np.einsum("ij,ij->i", pts[lid, :2] - self.points0[ball, :2], n3)
            follow = toward < 0
            pts[ball[follow], :2] = pts[lid[follow], :2]
            pts[ball[~follow], :2] = self.points0[ball[~follow], :2]
        for ids in pm.eyeballs.values():
            pts[ids, 2] = EYEBALL_DEPTH

    def _place_cavity(self, pts: np.ndarray) -> None:
        """The mouth interior spans the gap between the two rims of the lip seam, just behind the picture."""
        top, mid, bottom = self.cavity
        up = pts[self.seam_upper]
        lo = pts[self.seam_lower]
        pts[top] = up
        pts[bottom] = lo
        pts[mid] = 0.5 * (up + lo)
        pts[np.concatenate(self.cavity), 2] = CAVITY_DEPTH

    def _lips_meet(self, pts: np.ndarray) -> int:
        """Knowledge rule of a flat mouth: the lower lip stops where it would pass above the upper one.

        Compared at the same x (the rims may slide sideways against each other, as in shift_jaw).
        """
        up = pts[self.seam_upper]
        order = np.argsort(up[:, 0])
        xu, yu = up[order, 0], up[order, 1]
        inner = self.seam_lower[1:-1]
        lo = pts[inner]
        inside = (lo[:, 0] > xu[0]) & (lo[:, 0] < xu[-1])
        limit = np.interp(lo[:, 0], xu, yu)
        bad = inside & (lo[:, 1] > limit + 1e-9)  # model axes: y up, so "above" is larger
        if bad.any():
            pts[inner[bad], 1] = limit[bad]
        return int(bad.sum())

    def _area_terms(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """area(s) = A0 + s·B + s²·C (twice the signed area, y up) of each triangle for displacements s·d."""
        p0 = self.points0[: self.n_photo, :2]
        t = self.triangles
        e1, e2 = p0[t[:, 1]] - p0[t[:, 0]], p0[t[:, 2]] - p0[t[:, 0]]
        f1, f2 = d[t[:, 1]] - d[t[:, 0]], d[t[:, 2]] - d[t[:, 0]]

        def cross(u, v):
            return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

        return cross(e1, e2), cross(e1, f2) + cross(f1, e2), cross(f1, f2)

    def safe_range(self, number: int) -> tuple[float, float]:
        """The values of one FAP, alone, that keep every triangle above MIN_AREA_FRACTION of its area."""
        if not hasattr(self, "_safe"):
            self._safe: dict[int, tuple[float, float]] = {}
        if number not in self._safe:
            unit = np.zeros(N_FAPS)
            unit[number - 1] = 1.0
            col = (self.matrix @ couple_lips(unit)).reshape(self.n, 3)[: self.n_photo, :2]
            A0, B, C = self._area_terms(col)
            target = MIN_AREA_FRACTION * A0
            hi = float(first_crossing(A0, B, C, target).min())
            lo = -float(first_crossing(A0, -B, C, target).min())
            self._safe[number] = (lo * 0.999 if np.isfinite(lo) else -np.inf, hi * 0.999 if np.isfinite(hi) else np.inf)
        return self._safe[number]

    def _limit_faps(self, f: np.ndarray) -> tuple[np.ndarray, dict[int, tuple[float, float]]]:
        out = f.copy()
        clamped = {}
        for i in np.nonzero(f)[0]:
            if i < 2:
                continue
            lo, hi = self.safe_range(i + 1)
            v = min(max(f[i], lo), hi)
            if v != f[i]:
                clamped[i + 1] = (float(f[i]), float(v))
                out[i] = v
        return out, clamped

    def _unfold(self, pts: np.ndarray) -> tuple[np.ndarray, float]:
        """Scale the displacement back (exactly, per triangle) so that no triangle gets below the minimum area."""
        p0 = self.points0[:, :2]
        d = pts[:, :2] - p0
        A0, B, C = self._area_terms(d[: self.n_photo])
        target = MIN_AREA_FRACTION * A0
        if np.all(A0 + B + C >= target):
            return pts, 1.0
        s = float(min(1.0, first_crossing(A0, B, C, target).min())) * 0.999
        out = pts.copy()
        out[:, :2] = p0 + s * d
        return out, s


@dataclass
class PhotoScene:
    """Everything needed to animate one photo face: the file, its FaceMesh, rig and deformer."""

    photo: PhotoFace
    face: FaceMesh
    rig: Rig
    deformer: PhotoDeformer

    def image_points(self, faps: np.ndarray) -> np.ndarray:
        return to_image(self.deformer.deform(faps))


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


def render_cli(args) -> int:
    """What `fba render --photo PHOTOFACE.json --pose NAME[,NAME...] OUT.png [--size WxH]` runs (muscles.photo_cli)."""
    from muscles.photo_cli import render_cli as run  # noqa: PLC0415

    return run(args)
