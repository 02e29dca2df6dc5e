"""The jaw as a rotation about its joint axis, blended over the skin, and the lips' contact rule.

Why a rotation: a jaw that drops straight down (a translation) shears the skin where the moving and the still
parts meet and tears a line under the chin. The mandible turns about the condyles' left–right axis while the
condyles glide forwards and down the articular eminence; this module does the same, with the glide chosen so
that feature point 2.1 moves exactly ``value × MNS`` straight down, as the standard defines `open_jaw`.

Why harmonic weights: each vertex carries a share ``w`` of the jaw's rigid motion, 1 on the jaw, 0 on the
skull, and in the band between them ``w`` solves Laplace's equation over the mesh (then a smoothstep, so the
band starts and ends without a kink). A harmonic share has no ripples, so the blended skin stretches evenly.
Distances are measured along the mesh, so across the mouth slit the two lips are far apart: the middle of
the upper lip stays, the middle of the lower lip goes with the jaw, and near the mouth corners both lips
take part of the motion, which rounds the open mouth's corners instead of making a box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.sparse.linalg import spsolve
from scipy.spatial import cKDTree

#: The articular eminence's slope: the condyles glide forwards and down at this angle below the horizontal
#: (this project's choice, about the eminence's inclination in adults).
GLIDE_ANGLE = np.radians(40.0)
#: Lips apart at rest: their facing edges count where closer than this fraction of the give depth.
FACING_GAP = 0.5
#: How far beyond the jaw (a fraction of the jaw muscle's radius, along the mesh) its motion fades out.
JAW_BAND_OUT = 1.0
#: How far behind the jaw joint (a fraction of the jaw muscle's radius) the jaw's motion has faded out.
JAW_BEHIND = 0.5
#: The height (a fraction of MNS0) over which the mouth's interior stretches from its still roof to its floor.
INTERIOR_BAND = 0.6
#: The middle part of the mouth's width that opens fully; beyond it the opening closes as a quarter ellipse.
MOUTH_STRAIGHT = 0.3
MOUTH_ROUND = 1.0  # the exponent of the corners' curve: 1 a parabola, which meets the corner at a finite angle


def _edges(triangles: np.ndarray) -> np.ndarray:
    e = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    return np.unique(np.sort(e, axis=1), axis=0)


def edge_graph(points: np.ndarray, triangles: np.ndarray) -> sp.csr_matrix:
    """The mesh's edges as a symmetric sparse matrix of edge lengths."""
    e = _edges(triangles)
    ln = np.linalg.norm(points[e[:, 0]] - points[e[:, 1]], axis=1)
    n = len(points)
    rows, cols = np.concatenate([e[:, 0], e[:, 1]]), np.concatenate([e[:, 1], e[:, 0]])
    return sp.coo_matrix((np.concatenate([ln, ln]), (rows, cols)), shape=(n, n)).tocsr()


def graph_distance(graph: sp.csr_matrix, sources: np.ndarray, limit: float) -> np.ndarray:
    """Distance along the mesh from the nearest source vertex (inf beyond ``limit``)."""
    if not len(sources):
        return np.full(graph.shape[0], np.inf)
    return dijkstra(graph, directed=False, indices=sources, min_only=True, limit=limit)


Given = "tuple[np.ndarray, np.ndarray] | None"  # (vertex ids, their shares)


def harmonic_weights(points: np.ndarray, triangles: np.ndarray, one: np.ndarray, zero: np.ndarray,
                     given: Given = None, smooth: bool = True) -> np.ndarray:  # fmt: skip
    """w (N,) in [0, 1]: 1 on ``one``, 0 on ``zero`` (boolean masks), ``given`` = (ids, values) fixed too,
    harmonic elsewhere (edge weights 1/length).

    Vertices of a connected part with neither kind of constraint (a separate shell such as the mouth's dark
    interior) take the share of the nearest constrained or solved vertex, then are smoothed over their own part.
    """
    n = len(points)
    g = edge_graph(points, triangles)
    inv = g.copy()
    inv.data = 1.0 / np.maximum(inv.data, 1e-9)
    deg = np.asarray(inv.sum(axis=1)).ravel()
    fixed = one | zero
    w = np.zeros(n)
    w[one] = 1.0
    if given is not None and len(given[0]):
        fixed = fixed.copy()
        fixed[given[0]] = True
        w[given[0]] = given[1]
    ncomp, comp = connected_components(g, directed=False)
    has = np.bincount(comp[fixed], minlength=ncomp) > 0
    free = ~fixed & has[comp] & (deg > 0)
    if free.any():
        fi = np.nonzero(free)[0]
        L = (sp.diags(deg) - inv).tocsr()
        A = L[fi][:, fi].tocsc()
        b = -(L[fi][:, np.nonzero(fixed)[0]] @ w[fixed])
        w[fi] = np.clip(spsolve(A, b), 0.0, 1.0)
    known = fixed | free
    lone = ~known
    if lone.any() and known.any():
        tree = cKDTree(points[known])
        _, k = tree.query(points[lone])
        w[lone] = w[np.nonzero(known)[0][k]]
        W = sp.diags(1.0 / np.maximum(deg, 1e-12)) @ inv
        lone_ids = np.nonzero(lone & (deg > 0))[0]
        for _ in range(30):
            w[lone_ids] = (W @ w)[lone_ids]
    if smooth:
        s = w * w * (3.0 - 2.0 * w)
        if given is not None and len(given[0]):
            s[given[0]] = given[1]  # values given are kept as given
        w = s
    return w


def mouth_profile(x: np.ndarray, x_mid: float, half_width: float, straight: float = MOUTH_STRAIGHT) -> np.ndarray:
    """The open mouth's shape along its width: 1 in the middle ``straight`` fraction, falling as a quarter
    ellipse to 0 at the corners (so the corners are rounded, not a box)."""
    t = np.abs(np.asarray(x, float) - x_mid) / max(half_width, 1e-9)
    u = np.clip((t - straight) / (1.0 - straight), 0.0, 1.0)
    return (1.0 - u * u) ** MOUTH_ROUND


def jaw_share(points: np.ndarray, triangles: np.ndarray, jaw: np.ndarray, still: np.ndarray, band: float,
              given: Given = None, band_out: "float | None" = None) -> np.ndarray:  # fmt: skip
    """Each vertex's share of the jaw's motion: 1 on the jaw farther than ``band`` (mm, along the mesh) from
    the rest, 0 off it farther than ``band`` from the jaw and on ``still`` (groups that never move with it),
    ``given`` (ids, values) as given (the lip rims); harmonic in between."""
    g = edge_graph(points, triangles)
    band_out = band if band_out is None else band_out
    d_to_jaw = graph_distance(g, np.nonzero(jaw)[0], band_out * 1.01)
    d_to_rest = graph_distance(g, np.nonzero(~jaw & ~still)[0], band * 1.01)
    one = jaw & (d_to_rest >= band) & ~still
    zero = still | (~jaw & (d_to_jaw >= band_out))
    if given is not None:
        one[given[0]] = zero[given[0]] = False
    return harmonic_weights(points, triangles, one, zero, given)


@dataclass
class JawRotation:
    """The jaw's motion for ``open_jaw``: a rotation about the hinge's x axis plus the condyles' glide.

    ``ids``/``w`` are the vertices that move and their shares; ``arm`` is 2.1 relative to the hinge.
    """

    hinge: np.ndarray
    arm: np.ndarray
    ids: np.ndarray
    w: np.ndarray

    @classmethod
    def build(cls, hinge: np.ndarray, point: np.ndarray, w: np.ndarray) -> "JawRotation":
        ids = np.nonzero(w > 1e-6)[0]
        return cls(np.asarray(hinge, float), np.asarray(point, float) - hinge, ids, w[ids].copy())

    def angle(self, drop: float) -> float:
        """The rotation (radians) for a drop of 2.1 by ``drop`` mm: the part of the drop that the rotation makes
        while the glide along the eminence makes the rest (small-angle split, exact to first order)."""
        ry, rz = float(self.arm[1]), float(self.arm[2])
        k = abs(rz) + abs(ry) * np.tan(GLIDE_ANGLE)
        return drop / max(k, 1e-9)

    def transform(self, drop: float) -> tuple[np.ndarray, np.ndarray]:
        """(R, t): a point q of the jaw goes to hinge + R (q − hinge) + t; 2.1 goes exactly ``drop`` mm down."""
        a = self.angle(drop)
        c, s = np.cos(a), np.sin(a)
        R = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # positive a: the chin turns down and back
        t = np.array([0.0, -drop, 0.0]) - (R @ self.arm - self.arm)
        return R, t

    def apply(self, pts: np.ndarray, drop: float) -> None:
        """Move ``pts`` in place: each vertex by its share of the jaw's rigid motion (of where it is now)."""
        if not drop:
            return
        R, t = self.transform(drop)
        q = pts[self.ids] - self.hinge
        moved = q @ (R - np.eye(3)).T + t
        pts[self.ids] += self.w[:, None] * moved

    def columns(self, points: np.ndarray, n: int) -> sp.csc_matrix:
        """The motion as a (3n × 4) sparse matrix on the neutral positions: its product with
        `coefficients(drop)` is each vertex's share of the rotation (about x: y and z only) and the glide, so
        a frame's jaw joins the muscles' one sparse product (the lips' own motion then rides on the jaw's)."""
        q = points[self.ids] - self.hinge
        w = self.w
        ry, rz = 3 * self.ids + 1, 3 * self.ids + 2
        rows = np.concatenate([ry, ry, rz, rz, ry, rz])
        cols = np.concatenate([np.zeros_like(ry), np.ones_like(ry), np.zeros_like(rz), np.ones_like(rz),
                               np.full_like(ry, 2), np.full_like(rz, 3)])  # fmt: skip
        vals = np.concatenate([w * q[:, 1], -w * q[:, 2], w * q[:, 2], w * q[:, 1], w, w])
        return sp.csc_matrix((vals, (rows, cols)), shape=(3 * n, 4))

    def coefficients(self, drop: float) -> np.ndarray:
        """(cos a − 1, sin a, t_y, t_z) for `columns`:
        y' − y = (c−1)·qy − s·qz + t_y, z' − z = s·qy + (c−1)·qz + t_z."""
        if not drop:
            return np.zeros(4)
        R, t = self.transform(drop)
        return np.array([R[1, 1] - 1.0, R[2, 1], t[1], t[2]])


@dataclass
class LipContact:
    """Pressed lips stop at contact: where the lower lip's rim would rise above the upper lip's at the same x,
    each lip pushes the other back by its own share of the overlap (a lip that did not move towards the other
    just gives way, so one lip's FAP still moves its own point by the full value; two pressing lips meet at
    the sum of their motions), and each gives way over ``depth`` mm around its rim, so it squashes, not pokes."""

    up_rim: np.ndarray  # rim vertex pairs, sorted by neutral x
    lo_rim: np.ndarray
    gap0: np.ndarray  # how far the lower rim lies above the upper one in the neutral face where they overlap (≥ 0)
    up_ids: np.ndarray
    up_g: np.ndarray
    lo_ids: np.ndarray
    lo_g: np.ndarray
    x_of: np.ndarray  # neutral x of the pairs (and of the corners, at both ends, when known)
    touching: bool = True  # the rims are shared vertices in contact (else the lips' facing edges, a gap apart)

    @classmethod
    def build(cls, points: np.ndarray, triangles: np.ndarray, upper: np.ndarray, lower: np.ndarray,
              depth: float, contact: float, corners: "np.ndarray | None" = None) -> "LipContact | None":  # fmt: skip
        """The rims: lower-lip vertices within ``contact`` mm of an upper-lip vertex in the neutral face; for
        lips that do not touch (a gap at rest), each lip's facing edge: across the mouth, in x bins, the
        upper lip's lowest and the lower lip's highest vertex, where less than ``depth``/2 apart.

        Each lip gives way over the skin within ``depth`` mm of its rim along the mesh (the other lip left
        out of the mesh), so the skin beyond the lip's group goes along instead of tearing from it; the give
        falls to 0 at the mouth corners (``corners``' x), where the lips always meet."""
        up, lo = np.nonzero(upper)[0], np.nonzero(lower)[0]
        if not len(up) or not len(lo):
            return None
        d, k = cKDTree(points[up]).query(points[lo], distance_upper_bound=contact)
        ok = np.isfinite(d)
        touching = ok.sum() >= 3
        if touching:
            lo_rim, up_rim = lo[ok], up[k[ok]]
        elif corners is not None and len(corners) == 2:
            lo_rim, up_rim = _facing_edges(points, up, lo, min(corners), max(corners), FACING_GAP * depth)
            if len(lo_rim) < 3:
                return None
        else:
            return None
        order = np.argsort(points[lo_rim, 0])
        lo_rim, up_rim = lo_rim[order], up_rim[order]
        from muscles.model import parallel_falloff  # noqa: PLC0415

        graph = edge_graph(points, triangles)

        def give(rim: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            keep = np.nonzero(~other)[0]
            sub = graph[keep][:, keep]
            where = np.full(len(points), -1)
            where[keep] = np.arange(len(keep))
            dist = graph_distance(sub, where[rim], depth)
            g = parallel_falloff(np.minimum(dist, depth), depth)
            near = g > 1e-6
            return keep[near], g[near]

        ui, ug = give(up_rim, lower)
        li, lg = give(lo_rim, upper)
        x = points[lo_rim, 0]
        if corners is not None and len(corners) == 2:
            x = np.concatenate([[min(corners)], x, [max(corners)]])
        gap0 = np.maximum(0.0, points[lo_rim, 1] - points[up_rim, 1])
        return cls(up_rim, lo_rim, gap0, ui, ug, li, lg, x, bool(touching))

    def overlap(self, pts: np.ndarray) -> np.ndarray:
        """How far (mm) each lower rim vertex has risen past the upper rim at the same x, where it is now (the
        rims slide sideways against each other when the corners move); 0 where apart."""
        xu, yu = pts[self.up_rim, 0], pts[self.up_rim, 1]
        order = np.argsort(xu)
        above = pts[self.lo_rim, 1] - np.interp(pts[self.lo_rim, 0], xu[order], yu[order])
        return np.maximum(0.0, np.maximum(above, pts[self.lo_rim, 1] - yu) - self.gap0)

    def apply(self, pts: np.ndarray, points0: np.ndarray) -> float:
        """Resolve the overlap in place; returns the largest overlap found (mm)."""
        o = self.overlap(pts)
        worst = float(o.max()) if len(o) else 0.0
        if worst <= 1e-9:
            return 0.0
        rise = np.maximum(0.0, pts[self.lo_rim, 1] - points0[self.lo_rim, 1])  # the lower lip's push upwards
        fall = np.maximum(0.0, points0[self.up_rim, 1] - pts[self.up_rim, 1])  # the upper lip's push downwards
        push = np.maximum(rise + fall, 1e-12)
        down, up = o * fall / push, o * rise / push
        if len(self.x_of) > len(o):  # the corners, where the give is 0
            down, up = np.concatenate([[0.0], down, [0.0]]), np.concatenate([[0.0], up, [0.0]])
        pts[self.lo_ids, 1] -= np.interp(points0[self.lo_ids, 0], self.x_of, down) * self.lo_g
        pts[self.up_ids, 1] += np.interp(points0[self.up_ids, 0], self.x_of, up) * self.up_g
        return worst


def _facing_edges(points: np.ndarray, up: np.ndarray, lo: np.ndarray, x0: float, x1: float,
                  gap: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(lower, upper) vertex pairs of lips apart at rest: per 0.5-mm bin between the corners (10% inset), the
    lower lip's highest and the upper lip's lowest vertex, kept where they lie less than ``gap`` apart."""
    inset = 0.1 * (x1 - x0)
    edges = np.arange(x0 + inset, x1 - inset + 0.5, 0.5)

    def extreme(ids: np.ndarray, sign: float) -> dict[int, int]:
        b = np.digitize(points[ids, 0], edges)
        order = np.lexsort((sign * points[ids, 1], b))
        firsts = np.unique(b[order], return_index=True)[1]
        return {int(b[order][i]): int(ids[order][i]) for i in firsts if 0 < b[order][i] < len(edges)}

    top, bottom = extreme(lo, -1.0), extreme(up, 1.0)
    pairs = [(top[k], bottom[k]) for k in sorted(top) if k in bottom
             and abs(points[bottom[k], 1] - points[top[k], 1]) < gap]  # fmt: skip
    if not pairs:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    arr = np.array(pairs, dtype=np.int64)
    return arr[:, 0], arr[:, 1]


def rim_shares(points: np.ndarray, lips: LipContact, corners: list[int], ends: Given,
               sleeves: list[tuple[np.ndarray, bool]]) -> Given:  # fmt: skip
    """The jaw's share on the lip rims: the upper rim takes (1 − profile)/2 of the jaw's motion, the lower
    (1 + profile)/2, so the opening is ``profile`` × the jaw's, rounded at the corners, which go half-way
    (``ends``). A lip's inner sleeve (``sleeves``: ids, upper?) moves as its rim does at the same x."""
    xc = points[corners, 0]
    x_rim = points[lips.lo_rim, 0]
    prof = mouth_profile(x_rim, float(xc.mean()), 0.5 * float(abs(xc[0] - xc[1])))
    up, lo = 0.5 * (1 - prof), 0.5 * (1 + prof)
    ids = [lips.up_rim, lips.lo_rim, ends[0]]
    vals = [up, lo, ends[1]]
    for inner, upper in sleeves:
        ids.append(inner)
        vals.append(np.interp(points[inner, 0], x_rim, up if upper else lo))
    return np.concatenate(ids), np.concatenate(vals)


def jaw_for(d, m) -> JawRotation:
    """The jaw of deformer ``d`` from its jaw muscle ``m`` (a parallel muscle with a hinge): shares 1 on the
    follow groups, 0 on the excluded ones and behind the joint, harmonic across radius/2 inside and one radius
    outside their border; the lip rims and corners as `rim_shares` gives them."""
    touching = d._lips is not None and d._lips.touching
    follow = np.zeros(d.n, dtype=bool)
    for g in m.rules.follow:
        follow |= d.mask(g)
    still = np.zeros(d.n, dtype=bool)
    for g in m.rules.exclude:
        if g != "upper_lip" or not touching:  # with the rims known, their shares are given below
            still |= d.mask(g)
    # nothing behind the joint belongs to the jaw: the back of the neck stays
    still |= d.points0[:, 2] < m.hinge[2] - JAW_BEHIND * m.radius
    fps = d.rig.feature_points
    if m.point in fps:
        follow[fps[m.point]] = True
    # the mouth corners go half-way with the jaw (the inner ones 2.4/2.5 only where the rims are known: else
    # they may lie in the still upper lip)
    ends = [fps[k] for k in (("2.4", "2.5") if touching else ()) + ("8.3", "8.4") if k in fps]
    given: Given = (np.array(ends, dtype=np.int64), np.full(len(ends), 0.5))
    corners = [fps.get(k) for k in ("2.4", "2.5")]
    if d._lips is not None and d._lips.touching and None not in corners:
        sleeves = []
        for lip in ("upper_lip", "lower_lip"):
            if f"{lip}_inner" in d.rig.groups:  # the lip's sleeve (and whatever moves as it: cheek walls)
                inner = d.mask(f"{lip}_inner")
            else:
                inner = d.mask(lip) & d.mask("mouth_interior")
            sleeves.append((np.nonzero(inner)[0], lip == "upper_lip"))
        given = rim_shares(d.points0, d._lips, corners, given, sleeves)
    given = _interior_shares(d, given)
    if m.point in fps:  # the control point goes all the way, whatever the band around it (the key invariant)
        given = (np.concatenate([given[0], [fps[m.point]]]), np.concatenate([given[1], [1.0]]))
    tris = np.asarray(d.face.triangles)
    w = jaw_share(d.points0, tris, follow & ~still, still, 0.5 * m.radius, given, JAW_BAND_OUT * m.radius)
    return JawRotation.build(m.hinge, d.rig.fp_position(m.point, d.points0), w)


def _interior_shares(d, given: Given) -> Given:
    """The mouth's dark interior (a separate shell behind the teeth) opens with the jaw: its floor turns with
    it, its roof stays, and it stretches between them across the biting line (``INTERIOR_BAND`` × MNS0)."""
    fps = d.rig.feature_points
    if "mouth_interior" not in d.rig.groups or not {"2.2", "2.3"} <= set(fps):
        return given
    inside = d.mask("mouth_interior") & ~d.mask("upper_lip") & ~d.mask("lower_lip") & ~d.mask("skin")
    ids = np.setdiff1d(np.nonzero(inside)[0], given[0])
    if not len(ids):
        return given
    y_mid = 0.5 * (d.points0[fps["2.2"], 1] + d.points0[fps["2.3"], 1])
    h = INTERIOR_BAND * 1024.0 * float(d.rig.fapu.MNS)
    t = np.clip((y_mid - d.points0[ids, 1]) / h + 0.5, 0.0, 1.0)
    return np.concatenate([given[0], ids]), np.concatenate([given[1], t * t * (3.0 - 2.0 * t)])
