"""Eyelids over the eyes: the eye's surface by direction, the lids' slide over it, the lids following the gaze.

A lid is moved by its orbicular muscle (a column of M, in the eye's plane); then `LidSlide` pushes each
lid vertex that went in closer than its rest clearance back out over the eye's surface: in front of the eye
by changing its depth only (so a lid's feature point still moves exactly along y), elsewhere (the corners,
behind the eye's equator) along the ray from the pivot. The eye's surface is looked up by direction
(`EyeSurface`), not assumed a sphere about the pivot: imported eyes have a cornea that bulges or a pivot off
the sclera's centre. The slide is redone when the eye turns or thrusts, in the eye's own frame, so a
turning cornea pushes the lids out instead of passing through them.

The lids follow the gaze in pitch (`gaze_follow`): looking down lowers both lids, looking up raises them, as
a human's do (the upper lid by about the iris's own motion, the lower by less); this project's gains,
saturating so that an extreme gaze stays inside the lids' fold-free span.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from muscles.model import hat_weights, orbicular_falloff

#: The clearance (fraction of the eye's radius: 0.6 mm on a 12 mm eye) that skin further off the eye keeps.
KEEP_OFF = 0.05
#: What the midpoint of a stretched lid edge keeps off the eye, as a fraction of the eye's radius (0.1 mm on
#: a 12 mm eye), when its ends make room for its sag.
CHORD_CLEARANCE = 0.008
#: Direction grid of `EyeSurface` (cells per π in polar angle; twice that in azimuth).
SURFACE_CELLS = 90
#: How much of the iris's vertical motion each lid follows, and the most it follows (mm), down and up.
UPPER_FOLLOW, LOWER_FOLLOW = 0.8, 0.4
FOLLOW_DOWN_MM, FOLLOW_UP_MM = 3.0, 1.0


class EyeSurface:
    """The eye's radius towards any direction from its pivot (rest frame), from its vertices.

    Each cell of a polar/azimuth grid takes the largest radius of the four vertex directions nearest its
    centre, so the surface errs outwards (a lid kept off it never dips in between two vertices)."""

    def __init__(self, rel: np.ndarray) -> None:
        r = np.linalg.norm(rel, axis=1)
        keep = r > 1e-9
        rel, r = rel[keep], r[keep]
        nt, nph = SURFACE_CELLS, 2 * SURFACE_CELLS
        t = (np.arange(nt) + 0.5) * np.pi / nt
        ph = (np.arange(nph) + 0.5) * 2 * np.pi / nph - np.pi
        tt, pp = np.meshgrid(t, ph, indexing="ij")
        cells = np.stack([np.sin(tt) * np.cos(pp), np.sin(tt) * np.sin(pp), np.cos(tt)], axis=-1).reshape(-1, 3)
        _, k = cKDTree(rel / r[:, None]).query(cells, k=min(4, len(r)))
        self.grid = r[k].reshape(len(cells), -1).max(axis=1).reshape(nt, nph)
        self.largest = float(self.grid.max())
        # a sphere about its pivot (the built-in eyes) needs no look-up: the frame budget is a millisecond
        self.constant = self.largest if np.ptp(self.grid) <= 1e-9 * self.largest else None
        self.front = float(self.radius(np.array([[0.0, 0.0, 1.0]]))[0])

    def radius(self, rel: np.ndarray) -> np.ndarray:
        """Bilinear in the grid (continuous: a lid sliding across cells does not jump)."""
        if self.constant is not None:
            return np.full(len(rel), self.constant)
        nt, nph = self.grid.shape
        r = np.maximum(np.linalg.norm(rel, axis=1), 1e-12)
        t = np.arccos(np.clip(rel[:, 2] / r, -1.0, 1.0)) * (nt / np.pi) - 0.5
        p = (np.arctan2(rel[:, 1], rel[:, 0]) + np.pi) * (nph / (2 * np.pi)) - 0.5
        t = np.clip(t, 0.0, nt - 1.0)
        i0 = np.minimum(t.astype(np.int64), nt - 2)
        ft = t - i0
        j0 = np.floor(p).astype(np.int64)
        fp = p - j0
        j0 %= nph
        j1 = (j0 + 1) % nph
        g = self.grid
        top = g[i0, j0] * (1 - fp) + g[i0, j1] * fp
        bottom = g[i0 + 1, j0] * (1 - fp) + g[i0 + 1, j1] * fp
        return top * (1 - ft) + bottom * ft


class LidSlide:
    """Keeps one eye's lid vertices at their rest clearance above the eye's surface."""

    def __init__(self, points0: np.ndarray, pivot: np.ndarray, eye_ids: np.ndarray, lid_ids: np.ndarray,
                 triangles: "np.ndarray | None" = None) -> None:  # fmt: skip
        self.pivot = np.asarray(pivot, dtype=np.float64)
        self.surface = EyeSurface(points0[eye_ids] - self.pivot)
        self.ids = np.asarray(lid_ids, dtype=np.int64)
        rel0 = points0[self.ids] - self.pivot
        # a vertex keeps its rest clearance, or KEEP_OFF of the eye's radius if it was further: skin further off
        # may come nearer (a cheek pushed up under the lid), only not into the eye
        rest = np.linalg.norm(rel0, axis=1) - self.surface.radius(rel0)
        self.clear = np.minimum(rest, KEEP_OFF * self.surface.front)
        # the edges between slid vertices: a stretched edge is a chord that dips below its ends by L²/8r, so
        # its ends keep that much more off the eye (else a closed lid's long triangles cut into the cornea)
        self.nbr = np.zeros((len(self.ids), 0), dtype=np.int64)  # each slid vertex's slid neighbours, padded
        if triangles is not None and len(self.ids):
            local = np.full(len(points0), -1, dtype=np.int64)
            local[self.ids] = np.arange(len(self.ids))
            t = local[np.asarray(triangles)]
            e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
            e = np.unique(np.sort(e[(e >= 0).all(axis=1)], axis=1), axis=0)
            e = np.concatenate([e, e[:, ::-1]])
            e = e[np.argsort(e[:, 0], kind="stable")]
            deg = np.bincount(e[:, 0], minlength=len(self.ids))
            self.nbr = np.tile(np.arange(len(self.ids))[:, None], (1, int(deg.max()) if len(e) else 0))
            slot = np.arange(len(e)) - np.repeat(np.cumsum(deg) - deg, deg)
            self.nbr[e[:, 0], slot] = e[:, 1]  # padding points at the vertex itself: a zero-length edge
            d0 = rel0[:, None, :] - rel0[self.nbr]
            self.len0_sq = np.einsum("ijk,ijk->ij", d0, d0)

    def apply(self, pts: np.ndarray, pivot: np.ndarray, rot: "np.ndarray | None" = None) -> None:
        """Push the lids of ``pts`` (in place) back out over the eye at ``pivot`` turned by ``rot`` (eye to
        world) wherever they went in closer than their rest clearance: in depth only where the eye faces the
        viewer (within 60° of its front), along the ray from the pivot elsewhere (towards the corners the
        surface is steep, and a depth change would be large). Lids never get pulled in: a lid that rises
        leaves the eye a little, as a real lid folds into its crease, rather than dragging the skin after it."""
        if not len(self.ids):
            return
        rel = pts[self.ids] - pivot
        clear = self.clear
        if self.nbr.shape[1]:
            d = rel[:, None, :] - rel[self.nbr]
            sag = np.maximum(np.einsum("ijk,ijk->ij", d, d) - self.len0_sq, 0.0).max(axis=1) / (8 * self.surface.front)
            # only vertices near the eye need it; none at all while nothing stretches
            clear = np.maximum(clear, np.minimum(clear, CHORD_CLEARANCE * self.surface.front) + sag)
        n = np.sqrt(np.einsum("ij,ij->i", rel, rel))
        k = np.nonzero(n < self.surface.largest + clear)[0]  # the others cannot be in, whatever the direction
        if not len(k):
            return
        local = rel[k] if rot is None else rel[k] @ rot
        k = k[n[k] < self.surface.radius(local) + clear[k]]  # only these went in; the rest stay as they are
        if not len(k):
            return
        r, c = rel[k], clear[k]
        for _ in range(2):  # the direction changes with the depth; twice is within 0.01 mm on a bulging eye
            t = self.surface.radius(r if rot is None else r @ rot) + c
            m = np.sqrt(np.einsum("ij,ij->i", r, r))
            inside = m < t
            rad = t**2 - r[:, 0] ** 2 - r[:, 1] ** 2
            lift = inside & (r[:, 2] > 0.5 * m) & (rad > 0)
            r[lift, 2] = np.sqrt(rad[lift])
            ray = inside & ~lift
            r[ray] *= (t[ray] / np.maximum(m[ray], 1e-12))[:, None]
        pts[self.ids[k]] = pivot + r


def gaze_follow(f: np.ndarray, pitch_fap: int, lid_faps: tuple[int, int], unit: np.ndarray, radius: float) -> None:
    """Add to the lid FAPs in ``f`` (in place, FAP units) what the lids follow of the eye's pitch (+ looks
    down): the upper lid ``UPPER_FOLLOW`` and the lower ``LOWER_FOLLOW`` of the front of the eye's motion."""
    pitch = f[pitch_fap - 1] * unit[pitch_fap - 1]
    if not pitch:
        return
    iris = radius * np.sin(pitch)  # how far the front of the eye moves down (mm)
    close_t, close_b = lid_faps
    f[close_t - 1] += _saturate(UPPER_FOLLOW * iris) / unit[close_t - 1]  # close_t: + moves the upper lid down
    f[close_b - 1] -= _saturate(LOWER_FOLLOW * iris) / unit[close_b - 1]  # close_b: + moves the lower lid up


def _saturate(mm: float) -> float:
    cap = FOLLOW_DOWN_MM if mm > 0 else FOLLOW_UP_MM
    return float(cap * np.tanh(mm / cap))


#: How far past closed (1024 IRISD on a face whose IRISD0 is the eye's height) a lid may be driven before
#: skin beside the corners reaches the corners' line: blinks are sent up to about 1.18x closed.
LID_OVERSHOOT = 1.2


def lid_weights(x: np.ndarray, y: np.ndarray, dn: np.ndarray, m, knots: np.ndarray, own: np.ndarray) -> list:
    """An eyelid muscle's weights (one array per control with FAPs) at vertices with ellipse coordinates x, y
    and ellipse distance dn; ``own``: the vertex belongs to this lid's group.

    By columns: every vertex above (or below) the margin point at x moves by that point's share of the
    ellipse's own contraction, sqrt(1 − x²/a²) (a lid closed by its full height 2b meets the other lid all
    along the eye), fading with the paper's profile outside the ellipse. The motion thus never grows away
    from the margin, so no vertex overtakes its neighbour in the column (by rays, as before, the skin above
    the outer corner did, and folded). Capped by `lid_weight_cap`. Several controls share out along x.
    """

    def col(u: np.ndarray) -> np.ndarray:
        return np.sqrt(np.clip(1.0 - (u / m.a) ** 2, 0.0, None))

    radial = np.where(dn <= 1.0, 1.0, orbicular_falloff(np.minimum(dn, m.outer_ratio), m.outer_ratio))
    w = np.minimum(col(x) * radial, lid_weight_cap(x, y, m.a, m.b, m.half == "upper", own))
    hats = hat_weights(np.clip(x / m.a, -1.0, 1.0), knots / m.a) if len(knots) > 1 else np.ones((1, len(x)))
    # each control's own point moves by exactly its FAP (the key invariant), not by sqrt(1 − x²/a²) of it
    at_knots = np.maximum(np.einsum("kn,k->n", hats, col(knots)), 1e-9)
    return [np.minimum(w / at_knots, 1.0) * h for h in hats]


def lid_weight_cap(x: np.ndarray, y: np.ndarray, a: float, b: float, upper: bool, own: np.ndarray) -> np.ndarray:
    """The most a lid's weight may be at each vertex so that, closed by the eye's full height 2b, no vertex
    passes the other lid's margin (a vertex of the lid) or the corners' line (skin beside the lid, which the
    other half does not move): w·2b ≤ the vertex's distance to that line. On the margin the cap equals the
    margin's weight, so the lids still meet; beside the corners it leaves room for `LID_OVERSHOOT`."""
    across = np.where(own, np.sqrt(np.clip(1.0 - (x / a) ** 2, 0.0, None)) * b, 0.0)  # the other margin, |y|
    gap = (y + across) if upper else (across - y)
    room = np.where(own, np.interp(np.abs(x) / a, [0.9, 1.0], [1.0, 1.0 / LID_OVERSHOOT]), 1.0 / LID_OVERSHOOT)
    return np.clip(gap, 0.0, None) * room / (2 * b)
