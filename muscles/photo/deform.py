"""The photo face's deformer: the project's `Deformer` plus what only a flat picture needs.

Its muscle weights are the Deformer's, with the photo's corner muscles, lip sides and jaw taper
(`photo_rigging`); after the linear part, each frame the lips never cross, closing lids slide over the
eyes, the mouth interior is laid between the lips, and two guards keep every triangle the right way
round: a FAP beyond its own safe range is clamped to it, and what still folds is scaled back. `last_clamp`
says what was done; with ``warn`` set it is also a `PhotoClampWarning`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from codec.faps import N_FAPS, fap_name
from muscles.deform import Contribution, Deformer
from muscles.faces.mesh import FaceMesh
from muscles.model import polyline_distance
from muscles.photo.mesh import CAVITY_DEPTH, EYEBALL_DEPTH, PhotoMesh, to_image
from muscles.photo.rigging import CORNERS, INNER_CONTOUR, JAW_TAPER, OUTER_CONTOUR, SIDES
from muscles.resolve import couple_lips
from muscles.rig import Rig

#: A triangle may shrink to this fraction of its neutral area before a frame is scaled back.
MIN_AREA_FRACTION = 0.02


class PhotoClampWarning(UserWarning):
    """A frame was scaled back because it would have folded the photo over itself."""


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

    lip_contact = False  # a flat mouth has its own rule (_lips_meet)
    #: none of a head's skin slides: in a picture the scalp's reaches the image's top, and a lower lid drawn
    #: sideways as the upper one shuts would drag the eye's edge with it (a picture's lids: _lids_over_eyes)
    skin_slides = False

    def __init__(self, face: FaceMesh, rig: Rig) -> None:
        super().__init__(face, rig)
        pm: PhotoMesh = face.photo_mesh
        self.seam_upper = pm.seam_upper
        self.seam_lower = pm.seam_lower
        self.seam_normal = np.column_stack([pm.seam_normal[:, 0], -pm.seam_normal[:, 1]])  # model axes
        self.triangles = np.asarray(pm.triangles)  # the picture's triangles (the cavity may be flat)
        self.n_photo = pm.n_points
        self.cavity = face.cavity
        self.last_clamp = Clamp(1.0, 0)
        self.warn = False  # the CLI turns this on: a clamped still says so on stderr

    def muscle_contributions(self, m):
        if m.name not in CORNERS:
            n_photo = self.face.photo_mesh.n_points
            contribs = super().muscle_contributions(m)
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
        from muscles.model import parallel_falloff  # noqa: PLC0415

        _, inner, outer = CORNERS[m.name]
        p = self.points0
        # distance from the corner segment (outer corner to inner corner): both corners get weight 1
        inner_fp = "2.4" if m.point == "8.3" else "2.5"
        seg = [self.rig.fp_position(m.point, p)[:2]]
        if inner_fp in self.rig.feature_points:
            seg.append(self.rig.fp_position(inner_fp, p)[:2])

        d = polyline_distance(p[:, :2], np.array(seg))
        d[self.face.photo_mesh.n_points :] = np.inf  # not the mouth interior
        idx = np.nonzero(d < m.radius)[0]
        w = self.apply_rules(parallel_falloff(d[idx], m.radius), m.rules, idx)
        lam = self._outer_share(idx)
        fps = self.rig.feature_points
        if inner_fp in fps and fps.get(m.point) == fps[inner_fp]:
            lam[idx == fps[inner_fp]] = 0.5  # one vertex for both corners: the two FAPs share it (see couple_lips)
        out = [Contribution(f, idx, w * (1.0 - lam)) for f in inner]
        out += [Contribution(f, idx, w * lam) for f in outer]
        return out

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

    def deform(self, faps: np.ndarray, out: np.ndarray | None = None, couple: bool = True) -> np.ndarray:
        f = np.asarray(faps, dtype=np.float64)
        if f.shape != (N_FAPS,):
            raise ValueError(f"a FAP vector has {N_FAPS} values, got shape {f.shape}")
        f, limited = self._limit_faps(f)
        pts = super().deform(f, couple=couple)
        pts[:, 2] = 0.0  # a photograph stays flat (depth FAPs have no picture to show)
        met = self._lips_meet(pts)
        self._lids_over_eyes(pts)
        pts, scale = self._unfold(pts)
        self._place_cavity(pts)
        self.last_clamp = Clamp(scale, met, limited)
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
