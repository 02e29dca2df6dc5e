"""Eyelids over the eyes: the eye's surface by direction, the lids' slide over it, the lids following the gaze.

A lid is moved by its orbicular muscle (a column of M, in the eye's plane); then `LidSlides` pushes each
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

import math

import numpy as np
from scipy.spatial import cKDTree

from codec.faps import DIRECTION
from muscles.model import hat_weights, kernel, orbicular_falloff, turn_rows
from muscles.surface import upper_lid_slide

#: The clearance (fraction of the eye's radius: 0.6 mm on a 12 mm eye) that skin further off the eye keeps.
KEEP_OFF = 0.05
#: What the midpoint of a stretched lid edge keeps off the eye, as a fraction of the eye's radius (0.1 mm on
#: a 12 mm eye), when its ends make room for its sag.
CHORD_CLEARANCE = 0.008
#: How much less than a pushed vertex its neighbour is pushed out, per mm between them (and the most rounds
#: of spreading the push along the lid's edges). Was 1.0: with the ICT lid's ring reaching to the crease
#: (`rig_build.LID_REACH`) a margin vertex pushed 0.6 mm out over the cornea carried nothing to its neighbour
#: 1.8 mm away, and their downward-facing triangle turned over at close_t 230–270 (and in sadness).
CARRY_SLOPE = 0.5
CARRY_ROUNDS = 32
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
        # each cell's four corners in one row, the azimuth wrapped on both sides: a look-up is one gather
        g = np.concatenate([self.grid[:, -1:], self.grid, self.grid[:, :1]], axis=1)
        self.corners = np.stack([g[:-1, :-1], g[:-1, 1:], g[1:, :-1], g[1:, 1:]], axis=-1).reshape(-1, 4)
        self.front = float(self.radius(np.array([[0.0, 0.0, 1.0]]))[0])

    def radius(self, rel: np.ndarray) -> np.ndarray:
        """Bilinear in the grid (continuous: a lid sliding across cells does not jump)."""
        if self.constant is not None:
            return np.full(len(rel), self.constant)
        return _radii(self.corners, np.ascontiguousarray(rel, dtype=np.float64).reshape(-1, 3))


@kernel(inline="always")
def _bilinear(corners: np.ndarray, base: int, x: float, y: float, z: float) -> float:
    """`EyeSurface.radius` towards (``x``, ``y``, ``z``) in the cells ``corners`` (several eyes' stacked: ``base``
    is this eye's first row). Compiled (numba), as `_slide` that calls it: per direction, not per array."""
    nt, nph = SURFACE_CELLS, 2 * SURFACE_CELLS
    c = min(max(z / max(math.sqrt((x * x + y * y) + z * z), 1e-12), -1.0), 1.0)
    t = min(max(math.acos(c) * (nt / np.pi) - 0.5, 0.0), nt - 1.0)
    i0 = min(int(t), nt - 2)
    ft = t - i0
    p = (math.atan2(y, x) + np.pi) * (nph / (2 * np.pi)) - 0.5
    j0 = math.floor(p)
    fp = p - j0
    row = base + i0 * (nph + 1) + int(j0) + 1  # the row of cell (i0, j0) in `corners`, whose azimuth starts at -1
    gp = 1.0 - fp
    top = corners[row, 0] * gp + corners[row, 1] * fp
    bottom = corners[row, 2] * gp + corners[row, 3] * fp
    return top * (1.0 - ft) + bottom * ft


@kernel
def _radii(corners: np.ndarray, rel: np.ndarray) -> np.ndarray:
    out = np.empty(len(rel))
    for i in range(len(rel)):
        out[i] = _bilinear(corners, 0, rel[i, 0], rel[i, 1], rel[i, 2])
    return out


class LidSlide:
    """One eye's lid vertices, their rest clearance above the eye's surface and their edges (see `LidSlides`)."""

    def __init__(self, points0: np.ndarray, pivot: np.ndarray, eye_ids: np.ndarray, lid_ids: np.ndarray,
                 triangles: "np.ndarray | None" = None) -> None:  # fmt: skip
        self.pivot = np.asarray(pivot, dtype=np.float64)
        self.eye_ids = np.asarray(eye_ids, dtype=np.int64)
        self.where = 3 * self.eye_ids + np.arange(3)[:, None]  # (3, n): the eye's coordinates in the flat points
        # an eye whose vertices are one run of ids (both faces' are) turns as a slice: no gather, no scatter
        ends = (int(self.eye_ids[0]), int(self.eye_ids[-1]) + 1) if len(self.eye_ids) else (0, 0)
        self.run = slice(*ends) if np.array_equal(self.eye_ids, np.arange(*ends)) else None
        self.surface = EyeSurface(points0[eye_ids] - self.pivot)
        self.ids = np.asarray(lid_ids, dtype=np.int64)
        rel0 = points0[self.ids] - self.pivot
        # a vertex keeps its rest clearance, or KEEP_OFF of the eye's radius if it was further: skin further off
        # may come nearer (a cheek pushed up under the lid), only not into the eye
        rest = np.linalg.norm(rel0, axis=1) - self.surface.radius(rel0)
        self.clear = np.minimum(rest, KEEP_OFF * self.surface.front)
        # the edges between slid vertices (local ids): a stretched edge is a chord that dips below its ends by
        # L²/8r, so its ends keep that much more off the eye (else a closed lid's long triangles cut the cornea)
        self.edges = np.zeros((0, 2), dtype=np.int64)
        if triangles is not None and len(self.ids):
            local = np.full(len(points0), -1, dtype=np.int64)
            local[self.ids] = np.arange(len(self.ids))
            t = local[np.asarray(triangles)]
            e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
            self.edges = np.unique(np.sort(e[(e >= 0).all(axis=1)], axis=1), axis=0)
        d0 = rel0[self.edges[:, 0]] - rel0[self.edges[:, 1]]
        self.len0_sq = np.einsum("ij,ij->i", d0, d0)


class LidSlides:
    """Turns the eyes and keeps their lid vertices at their rest clearance above their surfaces, all eyes in
    one pass (`_slide`).

    Why one pass: the eyes' lids are apart (``joint``), so sliding them together after turning both eyes is
    what sliding each after turning it was. Lids shared between eyes (or lying on the other eyeball) are slid
    one eye at a time, each right after its eye turns."""

    def __init__(self, slides: "dict[str, LidSlide]") -> None:
        self.slides = slides
        lids = [s.ids for s in slides.values()]
        mine = [np.concatenate([s.ids, s.eye_ids]) for s in slides.values()]
        self.joint = not any(np.intersect1d(a, b).size for i, a in enumerate(lids)
                             for j, b in enumerate(mine) if i != j)  # fmt: skip
        self._passes: dict[tuple, _Pass] = {}

    def apply(self, pts: np.ndarray, moves: "dict[str, tuple[np.ndarray, np.ndarray | None]]") -> None:
        """Turn each eye in ``moves`` (key: its pivot now and its rotation eye to world, or None) rigidly about
        its pivot, and push its lids back out over it (`_Pass.apply`); ``pts`` in place."""
        if not moves:
            return
        work = pts if pts.flags.c_contiguous else np.ascontiguousarray(pts)  # written through a flat view
        flat = work.reshape(-1)
        for keys in [tuple(moves)] if self.joint else [(k,) for k in moves]:
            for key in keys:
                pivot, rot = moves[key]
                run = self.slides[key].run
                if rot is not None and run is not None:
                    turn_rows(work[run], rot, pivot)
                elif rot is not None:  # the eye's rows x, y, z from its pivot, turned
                    q = flat.take(self.slides[key].where)
                    q -= pivot[:, None]
                    q = rot @ q
                    q += pivot[:, None]
                    flat[self.slides[key].where.reshape(-1)] = q.reshape(-1)
            if keys not in self._passes:
                self._passes[keys] = _Pass([self.slides[k] for k in keys])
            self._passes[keys].apply(work, [moves[k] for k in keys])
        if work is not pts:
            pts[...] = work


class _Pass:
    """Some eyes' `LidSlide` data end to end, for one `_slide` call a frame: each vertex's eye, its clearances,
    its edges (with their rest lengths) and its neighbours."""

    def __init__(self, slides: "list[LidSlide]") -> None:
        sizes = [len(s.ids) for s in slides]
        ends = np.cumsum(sizes)
        self.ids = np.concatenate([s.ids for s in slides])
        n = len(self.ids)
        self.eye = np.repeat(np.arange(len(slides)), sizes)
        self.where = 3 * self.ids + np.arange(3)[:, None]  # (3, n): the coordinates' places in the flat points
        front = np.array([s.surface.front for s in slides])[self.eye]
        self.clear = np.concatenate([s.clear for s in slides])
        self.chord = np.minimum(self.clear, CHORD_CLEARANCE * front)
        self.sag_den = 8 * front
        self.largest = np.array([s.surface.largest for s in slides])[self.eye]
        self.edges = np.concatenate([s.edges + a for s, a in zip(slides, ends - sizes)]).reshape(-1, 2)
        self.len0_sq = np.concatenate([s.len0_sq for s in slides])
        # each vertex's neighbours as a table, a row per vertex, padded with an infinitely long edge (never
        # carried along); a vertex pushed less than CARRY_SLOPE × its shortest edge carries nothing
        end, other = np.concatenate([self.edges[:, 0], self.edges[:, 1]]), np.concatenate(self.edges[:, ::-1].T)
        order = np.argsort(end, kind="stable")
        end, other, len0 = end[order], other[order], np.sqrt(np.concatenate([self.len0_sq] * 2))[order]
        deg = np.bincount(end, minlength=n)
        slot = np.arange(len(end)) - np.repeat(np.cumsum(deg) - deg, deg)
        self.nbr = np.zeros((n, int(deg.max(initial=0))), dtype=np.int64)
        self.nbr_len = np.full(self.nbr.shape, np.inf)
        self.nbr[end, slot], self.nbr_len[end, slot] = other, len0
        self.reach = CARRY_SLOPE * np.where(self.nbr_len > 0, self.nbr_len, np.inf).min(axis=1, initial=np.inf)
        self.constant = None
        if all(s.surface.constant is not None for s in slides):
            self.constant = np.array([s.surface.constant for s in slides])[self.eye]
        cells = [len(s.surface.corners) for s in slides]
        self.corners = np.concatenate([s.surface.corners for s in slides])
        self.base = (np.cumsum(cells) - cells)[self.eye]

    def apply(self, pts: np.ndarray, moves: list) -> None:
        """Push the lids of ``pts`` (in place, C-contiguous) back out over each eye at its pivot turned by its
        rotation (eye to world, or None) wherever they went in closer than their rest clearance (`_slide`)."""
        if not len(self.ids):
            return
        pivots = np.array([pivot for pivot, _ in moves], dtype=np.float64)
        rots = np.array([np.eye(3) if rot is None else rot for _, rot in moves], dtype=np.float64)
        turned = np.array([rot is not None for _, rot in moves])
        constant = self.constant is not None
        _slide(pts.reshape(-1), self.where, self.eye, pivots, rots, turned, self.clear, self.chord, self.sag_den,
               self.largest, self.constant if constant else self.largest, constant, self.corners, self.base,
               self.edges, self.len0_sq, self.nbr, self.nbr_len, self.reach)  # fmt: skip


@kernel(inline="always")
def _radius_at(i, x, y, z, eye, rots, turned, corners, base, constant, has_constant) -> float:
    """The surface radius of vertex ``i``'s eye towards (x, y, z) (world axes, from the pivot)."""
    if has_constant:
        return constant[i]
    e = eye[i]
    if turned[e]:  # looked up in the eye's frame: r @ rot
        R = rots[e]
        x, y, z = (R[0, 0] * x + R[1, 0] * y + R[2, 0] * z, R[0, 1] * x + R[1, 1] * y + R[2, 1] * z,
                   R[0, 2] * x + R[1, 2] * y + R[2, 2] * z)  # fmt: skip
    return _bilinear(corners, base[i], x, y, z)


@kernel
def _slide(flat, where, eye, pivots, rots, turned, clear0, chord, sag_den, largest, constant, has_constant,
           corners, base, edges, len0_sq, nbr, nbr_len, reach) -> None:  # fmt: skip
    """The lid slide (`LidSlides`), compiled (numba): at a few thousand vertices a numpy call's overhead cost
    more than its arithmetic (~90 calls, 0.5-0.7 ms a frame on the ICT head). In depth only where the eye
    faces the viewer (within 60° of its front), along the ray from the pivot elsewhere (towards the corners the
    surface is steep, and a depth change would be large). Lids never get pulled in: a lid that rises leaves the
    eye a little, as a real lid folds into its crease, rather than dragging the skin after it.

    Each vertex keeps its clearance, raised where its edges stretch (a stretched edge is a chord that dips below
    its ends by L²/8r); the push's direction changes with the depth, so a lifted vertex is pushed twice (within
    0.01 mm on a bulging eye; on a sphere about the pivot the first push lands on it). Then a pushed vertex
    carries its neighbours out (`CARRY_SLOPE`): pushed alone, a vertex in a fold of the skin (the ICT lid's
    crease, two layers half a millimetre apart) passed through the layer in front of it and turned its
    triangles over."""
    n = len(eye)
    rel = np.empty((n, 3))  # from each vertex's pivot
    for i in range(n):
        for a in range(3):
            rel[i, a] = flat[where[a, i]] - pivots[eye[i], a]
    sag = np.zeros(n)  # each vertex's most stretched edge
    for e in range(len(edges)):
        i, j = edges[e, 0], edges[e, 1]
        d0, d1, d2 = rel[i, 0] - rel[j, 0], rel[i, 1] - rel[j, 1], rel[i, 2] - rel[j, 2]
        s = (d0 * d0 + d1 * d1) + d2 * d2 - len0_sq[e]
        sag[i], sag[j] = max(sag[i], s), max(sag[j], s)
    new = rel.copy()
    pushed = np.zeros(n, dtype=np.bool_)
    lift = np.zeros(n, dtype=np.bool_)
    tt = np.empty(n)
    for i in range(n):  # the first push
        c = max(clear0[i], sag[i] / sag_den[i] + chord[i])
        sag[i] = c  # now the clearance
        x, y, z = rel[i, 0], rel[i, 1], rel[i, 2]
        m = math.sqrt((x * x + y * y) + z * z)
        if not m < largest[i] + c:  # cannot be in, whatever the direction
            continue
        t = _radius_at(i, x, y, z, eye, rots, turned, corners, base, constant, has_constant) + c
        if m < t:
            pushed[i], lift[i], tt[i] = True, _push(new, i, t, m), t
    if lift.any() and not has_constant:  # the second push: a lifted vertex's direction changed, look it up again
        for i in np.flatnonzero(pushed):
            x, y, z = new[i, 0], new[i, 1], new[i, 2]
            t = tt[i]
            if lift[i]:
                t = _radius_at(i, x, y, z, eye, rots, turned, corners, base, constant, has_constant) + sag[i]
            m = math.sqrt((x * x + y * y) + z * z)
            if m < t:
                _push(new, i, t, m)
    if nbr.shape[1]:
        _carry(rel, new, pushed, nbr, nbr_len, reach)
    for i in range(n):
        if pushed[i]:
            for a in range(3):
                flat[where[a, i]] = new[i, a] + pivots[eye[i], a]


@kernel(inline="always")
def _push(r, i, t, m) -> bool:
    """Put row ``i`` of ``r`` at ``t`` from the pivot (``m``: its length now): by a new depth in front, else
    along the ray. True where by depth."""
    x, y, z = r[i, 0], r[i, 1], r[i, 2]
    rad = t * t - x * x - y * y
    if z > 0.5 * m and rad > 0:
        r[i, 2] = math.sqrt(rad)
        return True
    s = t / max(m, 1e-12)
    r[i, 0], r[i, 1], r[i, 2] = x * s, y * s, z * s
    return False


@kernel
def _carry(rel, new, pushed, nbr, nbr_len, reach) -> None:
    """A pushed vertex carries its neighbours out with it: each slid vertex is pushed at least as far as any
    vertex ``CARRY_SLOPE`` × their rest distance away, less that, along its own way out (``new`` and ``pushed``
    in place). Rounds from the vertices raised last, each reading the pushes the round began with."""
    n = len(rel)
    push = np.zeros(n)
    for i in range(n):
        if pushed[i]:
            d0, d1, d2 = new[i, 0] - rel[i, 0], new[i, 1] - rel[i, 1], new[i, 2] - rel[i, 2]
            push[i] = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
    own = push.copy()
    front = np.flatnonzero(push > reach)
    for _ in range(CARRY_ROUNDS):
        if not len(front):
            break
        was = push.copy()
        reached = np.zeros(n, dtype=np.bool_)
        for i in front:
            for s in range(nbr.shape[1]):
                j = nbr[i, s]
                carried = was[i] - CARRY_SLOPE * nbr_len[i, s]
                if carried > was[j]:
                    push[j] = max(push[j], carried)
                    reached[j] = True
        front = np.flatnonzero(reached & (push > reach))
    for i in range(n):
        if push[i] > own[i] + 1e-9:
            x, y, z = new[i, 0], new[i, 1], new[i, 2]
            m = math.sqrt(x * x + y * y + z * z)
            more = push[i] - own[i]
            if z > 0.5 * m:  # in depth in front, as the push itself; else along the ray
                new[i, 2] = z + more
            else:
                m = max(m, 1e-12)
                new[i, 0], new[i, 1], new[i, 2] = x + more * (x / m), y + more * (y / m), z + more * (z / m)
            pushed[i] = True


def gaze_follow(f: np.ndarray, pitch_fap: int, lid_faps: tuple[int, int], unit: np.ndarray, radius: float) -> None:
    """Add to the lid FAPs in ``f`` (in place, FAP units) what the lids follow of the eye's pitch (+ looks
    down): the upper lid ``UPPER_FOLLOW`` and the lower ``LOWER_FOLLOW`` of the front of the eye's motion."""
    pitch = f[pitch_fap - 1] * unit[pitch_fap - 1]
    if not pitch:
        return
    iris = radius * math.sin(pitch)  # how far the front of the eye moves down (mm)
    close_t, close_b = lid_faps
    f[close_t - 1] += _saturate(UPPER_FOLLOW * iris) / unit[close_t - 1]  # close_t: + moves the upper lid down
    f[close_b - 1] -= _saturate(LOWER_FOLLOW * iris) / unit[close_b - 1]  # close_b: + moves the lower lid up


def _saturate(mm: float) -> float:
    cap = FOLLOW_DOWN_MM if mm > 0 else FOLLOW_UP_MM
    return cap * math.tanh(mm / cap)


#: How wide (× the ellipse's semi-axis a), towards the inner and the outer corner, the skin's bell
#: (1 − x²/w²)² is that the columns' profile takes where it exceeds the ellipse's own sqrt(1 − x²/a²)
#: (`column_profile`). The upper lid's reaches past the corners, furthest past the outer one: the scanned
#: eyeBlink_L brings the skin beside the outer corner down 2–4 mm and 2.4 mm still 1.3 a out, beside the inner
#: corner 1–2 mm. Was sqrt(1 − x²/(1.15 a)²) on both sides (fit 0.326 → 0.304); the corners' line still caps
#: it (`lid_weight_cap`), so the corners themselves stay. The lower lid keeps the ellipse's own (no scan asks more).
LID_COLUMNS = {"upper": (1.4, 1.8), "lower": (1.0, 1.0)}

#: How far past closed (1024 IRISD on a face whose IRISD0 is the eye's height) a lid may be driven before
#: skin beside the corners reaches the corners' line: blinks are sent up to about 1.18x closed.
LID_OVERSHOOT = 1.2


def column_profile(x: np.ndarray, a: float, widths: tuple[float, float], outer: float) -> np.ndarray:
    """How far each column of a lid moves (1 at x = 0) at ellipse coordinate ``x``: the ellipse's own
    sqrt(1 − x²/a²), so that a lid closed by its full height meets the other lid all along the eye, or where
    more, the skin's bell (1 − x²/w²)², w = `LID_COLUMNS`' (inner, outer) × a; ``outer`` is the sign of x on
    the outer corner's side."""
    x = np.asarray(x, dtype=np.float64)
    w = a * np.where(x * outer > 0, widths[1], widths[0])
    bell = np.clip(1.0 - (x / w) ** 2, 0.0, None) ** 2
    return np.maximum(np.sqrt(np.clip(1.0 - (x / a) ** 2, 0.0, None)), bell)


def lid_weights(x: np.ndarray, y: np.ndarray, dn: np.ndarray, m, knots: np.ndarray,
                base: "np.ndarray | float" = 1.0, mesh: "tuple | None" = None, outer: float = 1.0) -> list:  # fmt: skip
    """An eyelid muscle's weights (one array per control with FAPs) at vertices with ellipse coordinates x, y
    and ellipse distance dn; ``base``: the muscle's depth
    falloff and rules. With ``mesh`` = (vertex ids, rest points, triangles, the deformer) the weights are then
    `untangle`d. ``outer``: the sign of x towards the outer corner.

    By columns: every vertex above (or below) the margin point at x moves by that point's share of the
    lid's contraction, `column_profile` (a lid closed by its full height 2b meets the other lid all along the
    eye; wider beside the corners, where the cap keeps it from passing the other lid), fading with the
    paper's profile outside the ellipse. The motion thus never grows away
    from the margin, so no vertex overtakes its neighbour in the column (by rays, as before, the skin above
    the outer corner did, and folded). Capped by `lid_weight_cap`. Several controls share out along x.
    """
    def col(u: np.ndarray) -> np.ndarray:
        return column_profile(u, m.a, LID_COLUMNS[m.half], outer)

    radial = np.where(dn <= 1.0, 1.0, orbicular_falloff(np.minimum(dn, m.outer_ratio), m.outer_ratio))
    across = col(x) * m.b if mesh is None else np.minimum(col(x) * m.b, _other_margin(m, mesh[3], x, knots))
    w = np.minimum(col(x) * radial, lid_weight_cap(x, y, m.a, m.b, m.half == "upper", across))
    hats = hat_weights(np.clip(x / m.a, -1.0, 1.0), knots / m.a) if len(knots) > 1 else np.ones((1, len(x)))
    # each control's own point moves by exactly its FAP (the key invariant), not by sqrt(1 − x²/a²) of it
    at_knots = np.maximum(np.einsum("kn,k->n", hats, col(knots)), 1e-9)
    ws = [base * np.minimum(w / at_knots, 1.0) * h for h in hats]
    if mesh is None:
        return ws
    idx, points0, triangles, deformer = mesh
    f0 = next(c.faps[0] for c in m.controls if c.faps)
    direction, points = DIRECTION[f0 - 1], [deformer.rig.feature_points[c.point] for c in m.controls]
    slide = upper_lid_slide(deformer, f0) if deformer.skin_slides else None
    if slide is not None:  # the closing upper lid also slides towards the nose, by a share of its own motion
        share, toward = slide
        direction = direction + share[:, None] * toward
    closed = 1024 * deformer.unit[f0 - 1]  # mm: 1024 IRISD closes a lid (IRISD0 is the eye's height)
    pinned = np.concatenate([idx[np.broadcast_to(base, idx.shape) == 0.0], points])  # held by the rules; the points
    upper = base * np.minimum(lid_weight_cap(x, y, m.a, m.b, m.half == "upper", across) / at_knots, 1.0)
    return untangle(ws, idx, points0, triangles, direction, LID_OVERSHOOT * closed, LID_OPEN[m.half] * closed,
                    pinned, upper)  # fmt: skip


def _other_margin(m, deformer, x: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """How far (|y|, mm) the other lid's margin lies from the ellipse's axis at each x: the other lid group's
    front vertices (within `OTHER_MARGIN_DEPTH` of its frontmost: not its sleeve back over the eye) nearest
    this lid, bin by bin along x (where it has none, the ellipse's), shifted to meet the
    ellipse at the control point (whose weight stays 1). The ellipse's own margin is wrong near the inner
    corner of the built-in face, where the lower lid rises 2–3 mm above it: the upper lid passed behind it
    and the two lids' edges crossed in a zigzag."""
    swap = {"upper": "lower", "lower": "upper"}
    other = "_".join(swap.get(p, p) for p in m.half_group.split("_")) if m.half_group else None  # eyelid_lower_l
    xa, ya, za = deformer.orbicular_coordinates(m)
    ids = np.flatnonzero(deformer.mask(other)) if other in deformer.rig.groups else np.zeros(0, dtype=np.int64)
    ids = ids[np.hypot(xa[ids] / m.a, ya[ids] / m.b) < OTHER_MARGIN_REACH]
    edges = np.linspace(-1.0, 1.0, OTHER_MARGIN_BINS + 1)
    mid = (edges[:-1] + edges[1:]) / 2
    ell = np.sqrt(np.clip(1.0 - mid**2, 0.0, None)) * m.b
    prof = ell.copy()
    if len(ids):
        b = np.clip(np.digitize(xa[ids] / m.a, edges) - 1, 0, OTHER_MARGIN_BINS - 1)
        front = np.full(OTHER_MARGIN_BINS, -np.inf)
        np.maximum.at(front, b, za[ids])
        keep = za[ids] >= front[b] - OTHER_MARGIN_DEPTH  # the lid's front, not its sleeve back over the eye
        ids, b = ids[keep], b[keep]
        near = -ya[ids] if m.half == "upper" else ya[ids]  # |y| of the other margin: its vertices nearest this lid
        best = np.full(OTHER_MARGIN_BINS, np.inf)
        np.minimum.at(best, b, near)
        prof = np.where(np.isfinite(best), best, ell)
        prof += float(np.interp(knots[0] / m.a, mid, ell) - np.interp(knots[0] / m.a, mid, prof))
    return np.interp(x / m.a, mid, prof)


#: `_other_margin`: bins along the eye's width, how far out (in ellipse distances) the other lid is read, and
#: how far (mm) behind its front.
OTHER_MARGIN_BINS = 24
OTHER_MARGIN_REACH = 1.6
OTHER_MARGIN_DEPTH = 1.0


def lid_weight_cap(x: np.ndarray, y: np.ndarray, a: float, b: float, upper: bool,
                   across: "np.ndarray | None" = None) -> np.ndarray:  # fmt: skip
    """The most a lid's weight may be at each vertex so that, closed by the eye's full height 2b, no vertex
    passes the other lid's margin (across the eye) or the corners' line (beside the corners, where the other
    half does not move): w·2b ≤ the vertex's distance to that line. On the margin the cap equals the
    margin's weight, so the lids still meet; towards and beside the corners it leaves room for
    `LID_OVERSHOOT`. Every vertex across the eye is capped by the other margin, whatever its group: the ICT
    lid's back edge is no vertex of its lid group, and capped by the corners' line it held the margin back
    (through `untangle`) and the iris showed beside the closed lid."""
    if across is None:  # the other margin's |y|: the ellipse's, or the other lid's own (`_other_margin`)
        across = np.sqrt(np.clip(1.0 - (x / a) ** 2, 0.0, None)) * b
    gap = (y + across) if upper else (across - y)
    room = np.interp(np.abs(x) / a, [1.0, 1.1], [1.0, 1.0 / LID_OVERSHOOT])
    return np.clip(gap, 0.0, None) * room / (2 * b)


#: How far an upper and a lower lid are opened (a fraction of the fully closed travel, 1024 IRISD units) while
#: their weights stay fold-free: the library opens the upper lid by up to 280 (surprise), the lower not at all.
LID_OPEN = {"upper": 0.35, "lower": 0.15}
#: The share of its rest normal a triangle keeps at either end of its lid's travel (what `untangle` leaves
#: for the slide over the eye and for other FAPs acting at once), and closed (`LID_OVERSHOOT` × closed) a
#: triangle that faces the way the lid moves (the cosine over `AHEAD`): what the closing lid rolls over the eye,
#: the underside of its margin and the strip beside the ICT head's caruncle, over which its margin comes down.
#: Those kept 0.3 too, and held the margin beside the inner corner to 0.40–0.50 of its point's travel where the
#: scanned blink moves it by 0.45–0.52: at close_t 1080 it stayed 1.3 mm above the lower lid and the eyeball
#: showed between them. The scan squeezes those triangles to 0.07–0.3 of their rest normal. Every triangle at
#: 0.12 folded 4 beside the built-in face's outer corners at close_t 1200; those facing the motion by less than
#: 0.25 (the ICT head's sleeve behind its lid, which the slide then pushes off the eye) folded 2 at 1150.
KEEP_NORMAL = 0.3
KEEP_CLOSED = 0.08
AHEAD = 0.25
UNTANGLE_ROUNDS = 400


def untangle(ws: list, idx: np.ndarray, points0: np.ndarray, triangles: np.ndarray, direction: np.ndarray,
             close_mm: float, open_mm: float, pinned: np.ndarray, upper: np.ndarray) -> list:  # fmt: skip
    """A lid muscle's weights ``ws`` (on vertices ``idx``) changed as little as needed so that no triangle
    folds over anywhere along the lid's travel, from ``open_mm`` opened to ``close_mm`` closed.

    A lid moves its vertices along ``direction`` (3,), or each along its own (N, 3: the upper lid's slide
    towards the nose tilts it by vertex, `muscles.surface.upper_lid_slide`); a triangle's normal is then
    linear in the weights of its three vertices (``n = n0 + s·(G·w)`` in units of |n0|², exactly for one
    direction, to first order in their differences for several), so the fold-free condition is two linear bounds
    per triangle on the differences of its weights: one vertex may not overtake its neighbour, whatever the
    triangle's slant (the skin around the outer corner wraps back, where columns side by side in the eye's
    plane are above one another on the skin). The violated bounds are projected on, all at once and averaged
    per vertex, until none is left; ``pinned`` vertices (the control points, which move by exactly their
    FAP, and vertices the rules exclude) keep their weights, the others stay within [0, ``upper``] (the cap).
    The shares between several controls are kept."""
    total = np.sum(ws, axis=0)
    n = len(points0)
    w = np.zeros(n)
    w[idx] = total
    free = np.zeros(n, dtype=bool)
    free[idx] = True
    free[pinned] = False
    hi = np.zeros(n)
    hi[idx] = upper
    tri = np.asarray(triangles, dtype=np.int64)
    tri = tri[free[tri].any(axis=1)]
    a = points0[tri[:, 0]]
    e1, e2 = points0[tri[:, 1]] - a, points0[tri[:, 2]] - a
    n0 = np.cross(e1, e2)
    nn = np.einsum("ij,ij->i", n0, n0)
    ok = nn > 1e-12 * max(float(np.median(nn)) if len(nn) else 0.0, 1e-30)
    tri, e1, e2, n0, nn = tri[ok], e1[ok], e2[ok], n0[ok], nn[ok]
    d = np.broadcast_to(np.asarray(direction, dtype=np.float64), points0.shape)[tri]  # (T, 3 corners, 3)
    ga = -np.einsum("ij,ij->i", np.cross(d[:, 0], e2) + np.cross(e1, d[:, 0]), n0) / nn
    gb = np.einsum("ij,ij->i", np.cross(d[:, 1], e2), n0) / nn
    gc = np.einsum("ij,ij->i", np.cross(e1, d[:, 2]), n0) / nn
    g = np.column_stack([ga, gb, gc])  # n·n0/|n0|² = 1 + s·(g·w) for the travel s (mm, + closes)
    # bounds on g·w; closing, a triangle that faces the way the lid moves (the underside of its margin, the
    # strip beside the caruncle: what the closing lid rolls over the eye) may keep less (`KEEP_CLOSED`)
    dm = d.mean(axis=1)
    ahead = np.einsum("ij,ij->i", dm, n0) > AHEAD * np.linalg.norm(dm, axis=1) * np.sqrt(nn)
    top, bottom = (1.0 - KEEP_NORMAL) / open_mm, -(1.0 - np.where(ahead, KEEP_CLOSED, KEEP_NORMAL)) / close_mm
    for _ in range(UNTANGLE_ROUNDS):
        wt = w[tri]
        gw = np.einsum("ij,ij->i", g, wt)
        bad = (gw > top) | (gw < bottom)
        if not bad.any():
            break
        gb_, wb = g[bad], wt[bad]
        r = np.where(gw[bad] > top, 0.98 * top, 0.98 * bottom[bad]) - gw[bad]
        up = gb_ * r[:, None] > 0  # which way each vertex would go; one held at a bound cannot
        tb = tri[bad]
        m = free[tb] & np.where(up, wb < hi[tb] - 1e-12, wb > 1e-12)
        den = np.einsum("ij,ij->i", m * gb_, gb_)
        ok = den > 0
        step = (r[ok] / den[ok])[:, None] * m[ok] * gb_[ok]
        acc = np.zeros(n)
        cnt = np.zeros(n)
        np.add.at(acc, tb[ok].ravel(), step.ravel())
        np.add.at(cnt, tb[ok].ravel(), (m[ok] > 0).ravel())
        moved = cnt > 0
        if not moved.any():
            break
        w[moved] += acc[moved] / cnt[moved]
        w[free] = np.clip(w[free], 0.0, hi[free])
    new = w[idx]
    share = [np.where(total > 1e-12, wk / np.maximum(total, 1e-12), 1.0 / len(ws)) for wk in ws]
    return [new * s for s in share]
