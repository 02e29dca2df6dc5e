"""The jaw as a rotation about its joint axis, blended over the skin (the lips' contact rule: `muscles.lips`).

Why a rotation: a jaw that drops straight down (a translation) shears the skin where the moving and the still
parts meet and tears a line under the chin. The mandible turns about the condyles' left–right axis while the
condyles glide forwards and down the articular eminence; this module does the same. Feature point 2.1 moves
exactly ``value × MNS`` down, as the standard defines `open_jaw`, and back as far as the turn takes it less
the glide (`GLIDE_SHARE`): the chin of an opening jaw swings down and back, as a scanned one does.

Why harmonic weights: each vertex carries a share ``w`` of the jaw's rigid motion, 1 on the jaw, 0 on the
skull, and in the band between them ``w`` solves Laplace's equation over the mesh (then a smoothstep, so the
band starts and ends without a kink). A harmonic share has no ripples, so the blended skin stretches evenly.
Distances are measured along the mesh, so across the mouth slit the two lips are far apart: the middle of
the upper lip stays, the middle of the lower lip goes with the jaw, and near the mouth corners both lips
take part of the motion, which rounds the open mouth's corners instead of making a box.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.sparse.linalg import spsolve
from scipy.spatial import cKDTree

#: The articular eminence's slope: the condyles glide forwards and down at this angle below the horizontal
#: (this project's choice, about the eminence's inclination in adults).
GLIDE_ANGLE = np.radians(40.0)
#: The glide's length, a share of the one that would keep 2.1 straight down (1): the rest of the turn's back
#: motion stays, so the chin goes back by a third of its drop on the ICT head (0.33 at open_jaw 600) and
#: half on the default face (0.47). ICT-FaceKit's jawOpen takes its chin 28 mm down and 29 mm back; with 1
#: (straight down, before) its guarded fit was 0.401, with 0.5 and the wider bands below 0.298, 0.31 with the
#: lip corners sliding too (`muscles.surface`; docs/muscles.md, "The jaw and the lips"). The standard gives
#: open_jaw's direction, down; the depth of a turning jaw is this project's reading (UNVERIFIED), as the lids'
#: depth over the eyeball is.
GLIDE_SHARE = 0.5
#: How far inside the jaw's border (a fraction of the jaw muscle's radius, along the mesh) its share reaches 1.
#: At 0.5 a jaw that opened and went back (thrust_jaw −600) folded the skin where it meets the neck. With the
#: chin swinging back (`GLIDE_SHARE`) and both bands at 1.0, the skin under the jaw folded from open_jaw 1695 on
#: the ICT head and 1172 on the default face; at 2.0 from 2048 and 1980 (docs/muscles.md, "The jaw and the lips").
JAW_BAND_IN = 2.0
#: At most this fraction of the jaw's depth (the farthest any of its vertices lies from its border): a small
#: jaw keeps a core that moves rigidly.
JAW_CORE = 0.5
#: How far beyond the jaw (a fraction of the jaw muscle's radius, along the mesh) its motion fades out.
JAW_BAND_OUT = 2.0
#: How far behind the jaw joint (a fraction of the jaw muscle's radius) the jaw's motion has faded out.
JAW_BEHIND = 0.5
#: The height (a fraction of MNS0) over which the mouth's interior stretches from its still roof to its floor.
INTERIOR_BAND = 0.6
#: The middle part of the mouth's width that opens fully; beyond it the opening closes as a quarter ellipse.
MOUTH_STRAIGHT = 0.3
MOUTH_ROUND = 1.0  # the exponent of the corners' curve: 1 a parabola, which meets the corner at a finite angle


def _edges(triangles: np.ndarray) -> np.ndarray:
    """Each edge once, (a, b) with a < b, in lexicographic order: by one int64 key per edge (np.unique over rows
    sorts them as structured values: 0.2 s a call on the ICT head, four calls a start)."""
    e = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    n = int(e.max(initial=0)) + 1
    key = np.unique(e[:, 0].astype(np.int64) * n + e[:, 1])
    return np.column_stack([key // n, key % n]).astype(e.dtype)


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


def graph_within(graph: sp.csr_matrix, rim: np.ndarray, other: np.ndarray, limit: float) -> tuple:
    """(vertices, distance along the mesh) within ``limit`` of ``rim``, the vertices of the mask ``other`` (the
    other lip) left out of the mesh."""
    keep = np.nonzero(~other)[0]
    where = np.full(graph.shape[0], -1)
    where[keep] = np.arange(len(keep))
    dist = graph_distance(graph[keep][:, keep], where[rim[~other[rim]]], limit)
    near = np.isfinite(dist)
    return keep[near], dist[near]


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
    ``given`` (ids, values) as given (the lip rims); harmonic in between. ``band`` is at most `JAW_CORE` of
    the jaw's depth."""
    g = edge_graph(points, triangles)
    band_out = band if band_out is None else band_out
    d_to_jaw = graph_distance(g, np.nonzero(jaw)[0], band_out * 1.01)
    d_to_rest = graph_distance(g, np.nonzero(~jaw & ~still)[0], np.inf)
    depth = d_to_rest[jaw & np.isfinite(d_to_rest)]
    band = min(band, JAW_CORE * float(depth.max())) if len(depth) else band
    one = jaw & (d_to_rest >= band) & ~still
    zero = still | (~jaw & (d_to_jaw >= band_out))
    if given is not None:
        one[given[0]] = zero[given[0]] = False
    return harmonic_weights(points, triangles, one, zero, given)


@dataclass
class JawRotation:
    """The jaw's motion for ``open_jaw``: a rotation about the hinge's x axis plus the condyles' glide
    (`GLIDE_SHARE` of the one that would keep 2.1 straight down).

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
        k = abs(rz) + GLIDE_SHARE * abs(ry) * np.tan(GLIDE_ANGLE)
        return drop / max(k, 1e-9)

    def transform(self, drop: float) -> tuple[np.ndarray, np.ndarray]:
        """(R, t): a point q of the jaw goes to hinge + R (q − hinge) + t; 2.1 goes exactly ``drop`` mm down,
        and back by the turn's share the glide leaves (`GLIDE_SHARE`)."""
        a = self.angle(drop)
        c, s = np.cos(a), np.sin(a)
        R = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # positive a: the chin turns down and back
        t = np.array([0.0, -drop, 0.0]) - (R @ self.arm - self.arm)
        t[2] *= GLIDE_SHARE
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
        a = self.angle(drop)  # `transform` spelt out in floats: its 3×3 products cost more than the rest, per frame
        c, s = math.cos(a), math.sin(a)
        ry, rz = float(self.arm[1]), float(self.arm[2])
        return np.array([c - 1.0, s, -drop - (c * ry - s * rz - ry), -GLIDE_SHARE * (s * ry + c * rz - rz)])


def rim_shares(points: np.ndarray, lips, corners: list[int], ends: Given,
               sleeves: list[tuple[np.ndarray, bool]]) -> Given:  # fmt: skip
    """The jaw's share on the lip rims (``lips``: a `muscles.lips.LipContact`): the upper rim takes
    (1 − profile)/2 of the jaw's motion, the lower (1 + profile)/2, so the opening is ``profile`` × the jaw's,
    rounded at the corners, which go half-way (``ends``). A lip's inner sleeve (``sleeves``: ids, upper?)
    moves as its rim does at the same x."""
    xc = points[corners, 0] if lips.open_x is None else np.array(lips.open_x)  # the ends of the open slit

    def share(rim: np.ndarray, sign: float) -> tuple[np.ndarray, np.ndarray]:
        x = points[rim, 0]
        return x, 0.5 * (1 + sign * mouth_profile(x, float(xc.mean()), 0.5 * float(abs(xc[0] - xc[1]))))

    (xu, up), (xl, lo) = share(lips.up_rim, -1.0), share(lips.lo_rim, 1.0)
    ids = [lips.up_rim, lips.lo_rim, ends[0]]
    vals = [up, lo, ends[1]]
    for inner, upper in sleeves:
        ids.append(inner)
        vals.append(np.interp(points[inner, 0], *((xu, up) if upper else (xl, lo))))
    ids, vals = np.concatenate(ids), np.concatenate(vals)
    first = np.unique(ids, return_index=True)[1]  # a corner on both rims: one value (the same, 1/2)
    return ids[first], vals[first]


def jaw_for(d, m) -> JawRotation:
    """The jaw of deformer ``d`` from its jaw muscle ``m`` (a parallel muscle with a hinge): shares 1 on the
    follow groups, 0 on the excluded ones and behind the joint, harmonic across `JAW_BAND_IN` radii inside and
    `JAW_BAND_OUT` outside their border; the lip rims and corners as `rim_shares` gives them."""
    touching = d._lips is not None and d._lips.rims_known  # each lip's rim known: the jaw gives it its shares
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
    if touching and None not in corners:
        sleeves = [] if d._lips.bands is None else [(d._lips.bands[0], True), (d._lips.bands[1], False)]
        for lip in ("upper_lip", "lower_lip") if d._lips.touching else ():
            if f"{lip}_inner" in d.rig.groups:  # the lip's sleeve (and whatever moves as it: cheek walls), of
                inner = d.mask(f"{lip}_inner") & d.mask(lip)  # that lip only (a warped sleeve may cross the slit)
            else:
                inner = d.mask(lip) & d.mask("mouth_interior")
            sleeves.append((np.nonzero(inner)[0], lip == "upper_lip"))
        given = rim_shares(d.points0, d._lips, corners, given, sleeves)
    given = _interior_shares(d, given)
    if m.point in fps:  # the control point goes all the way, whatever the band around it (the key invariant)
        given = (np.concatenate([given[0], [fps[m.point]]]), np.concatenate([given[1], [1.0]]))
    tris = np.asarray(d.face.triangles)
    w = jaw_share(d.points0, tris, follow & ~still, still, JAW_BAND_IN * m.radius, given, JAW_BAND_OUT * m.radius)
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
