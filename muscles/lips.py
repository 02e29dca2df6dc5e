"""The lips' rims and their contact rule: pressed lips stop at contact instead of passing through each other.

Why rims: both the contact rule and the jaw (`muscles.jaw`, which shares the opening out along the rims so an
open mouth is rounded at the corners) need each lip's edge, the line of vertices that faces the other lip.
On a face whose lips touch at rest (the built-in one) the rims are the vertices the two lips share. Where the
lips are apart (the ICT-FaceKit head: 0.8 mm at the middle, each lip rolling into the mouth), the rims are
found as paths over each lip's mesh through its inner-contour points (2.5, 2.7, 2.2, 2.6, 2.4 for the upper
lip, 2.9, 2.3, 2.8 for the lower), each edge costing its length times how far it lies from the other lip: so
the path runs along the lip's edge, vertex by vertex. Picking per x bin the lowest (highest) vertex of each
lip, as before, mixed in vertices of the lip's outer face where the bins were sparse: the contact rule then
pushed single vertices and crumpled the upper lip (PP, anger, FF on the ICT head).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from muscles import model
from muscles.jaw import edge_graph, graph_distance, graph_within
from muscles.model import interp_matrix, kernel, parallel_falloff, two_knots

#: How far from its rim (a fraction of MNS0) a pressed lip gives way when it meets the other.
LIP_GIVE = 0.6
#: Lips closer than this (a fraction of MNS0) in the neutral face are in contact: their rims.
LIP_TOUCH = 0.002
#: Lips apart at rest: their facing edges count where closer than this fraction of the give depth.
FACING_GAP = 0.5
#: A rim path's edge costs its length × (1 + distance to the other lip / RIM_STIFF mm).
RIM_STIFF = 0.2
#: Lips apart at rest meet over an area: vertices this close (mm) to the other lip are compared in (x, z).
FACE_REACH = 1.5
#: ... and kept this far (mm) apart, so that no edge of one pokes through the other's triangles between vertices.
CLEARANCE = 0.15
#: ... and each lip's rim band (a fraction of MNS0, along the mesh), which the jaw moves as the rim itself.
RIM_BAND = 0.15
UPPER_CONTOUR = ("2.5", "2.7", "2.2", "2.6", "2.4")
LOWER_CONTOUR = ("2.5", "2.9", "2.3", "2.8", "2.4")


@dataclass
class LipContact:
    """Pressed lips stop at contact: where the lower lip's rim would rise above the upper lip's at the same x,
    each lip pushes the other back by its own share of the overlap (a lip that did not move towards the other
    just gives way, so one lip's FAP still moves its own point by the full value; two pressing lips meet at
    the sum of their motions), and each gives way over ``depth`` mm around its rim, so it squashes, not pokes."""

    up_rim: np.ndarray  # the upper rim, sorted by neutral x
    lo_rim: np.ndarray  # the lower rim, sorted by neutral x (the same length as up_rim where the lips touch)
    gap0: np.ndarray  # how far each lower rim vertex lies above the upper rim in the neutral face (≥ 0)
    up_ids: np.ndarray
    up_g: np.ndarray
    lo_ids: np.ndarray
    lo_g: np.ndarray
    x_of: np.ndarray  # neutral x of the lower rim (and of the corners, at both ends, when known)
    kind: str = "shared"  # "shared": vertices in contact; "paths": each lip's edge (`rim_paths`); "bins": pairs
    at_corner: "np.ndarray | bool" = False  # per lower rim vertex: one of the mouth corners
    open_x: "tuple[float, float] | None" = None  # lips apart at rest: the x span where the mouth slit is open
    faces: "tuple | None" = None  # lips apart at rest: (upper, lower) vertices facing each other, lower's clearance
    bands: "tuple | None" = None  # lips apart at rest: each lip's vertices within `RIM_BAND` of its rim

    @property
    def touching(self) -> bool:
        return self.kind == "shared"

    @property
    def rims_known(self) -> bool:
        """Each rim is its lip's whole edge (not pairs picked per x bin): the jaw may give it its shares."""
        return self.kind != "bins"

    @classmethod
    def build(cls, points: np.ndarray, triangles: np.ndarray, upper: np.ndarray, lower: np.ndarray,
              depth: float, contact: float, corners: "np.ndarray | None" = None,
              fps: "dict[str, int] | None" = None) -> "LipContact | None":  # fmt: skip
        """The rims: lower-lip vertices within ``contact`` mm of an upper-lip vertex in the neutral face; for
        lips that do not touch (a gap at rest), each lip's edge (`rim_paths`, from the inner-contour feature
        points ``fps``), else (no such points) per x bin the upper lip's lowest and the lower lip's highest
        vertex, where less than ``depth``/2 apart.

        Each lip gives way over the skin within ``depth`` mm of its rim along the mesh (the other lip left
        out of the mesh), so the skin beyond the lip's group goes along instead of tearing from it; the give
        falls to 0 at the mouth corners (``corners``' x), where the lips always meet."""
        up, lo = np.nonzero(upper)[0], np.nonzero(lower)[0]
        if not len(up) or not len(lo):
            return None
        d, k = cKDTree(points[up]).query(points[lo], distance_upper_bound=contact)
        ok = np.isfinite(d)
        touching = ok.sum() >= 3
        graph = edge_graph(points, triangles)
        if touching:
            kind, lo_rim, up_rim = "shared", lo[ok], up[k[ok]]
        elif fps is not None and set(UPPER_CONTOUR + LOWER_CONTOUR) <= set(fps):
            kind, (up_rim, lo_rim) = "paths", rim_paths(points, graph, upper, lower, fps)
        elif corners is not None and len(corners) == 2:
            kind, (lo_rim, up_rim) = "bins", _facing_edges(points, up, lo, min(corners), max(corners),
                                                           FACING_GAP * depth)  # fmt: skip
            if len(lo_rim) < 3:
                return None
        else:
            return None
        if kind == "paths":
            up_rim, lo_rim = up_rim[np.argsort(points[up_rim, 0])], lo_rim[np.argsort(points[lo_rim, 0])]
        else:
            order = np.argsort(points[lo_rim, 0])
            lo_rim, up_rim = lo_rim[order], up_rim[order]

        def give(rim: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            keep = np.nonzero(~other)[0]
            sub = graph[keep][:, keep]
            where = np.full(len(points), -1)
            where[keep] = np.arange(len(keep))
            dist = graph_distance(sub, where[rim[~other[rim]]], depth)  # (a corner may be the other lip's)
            g = parallel_falloff(np.minimum(dist, depth), depth)
            near = g > 1e-6
            return keep[near], g[near]

        ui, ug = give(up_rim, lower)
        li, lg = give(lo_rim, upper)
        x = points[lo_rim, 0]
        if corners is not None and len(corners) == 2:
            x = np.concatenate([[min(corners)], x, [max(corners)]])
        order = np.argsort(points[up_rim, 0])  # the upper rim's height at each lower rim vertex's x, at rest
        gap0 = np.maximum(0.0, points[lo_rim, 1] - np.interp(points[lo_rim, 0], *points[up_rim[order], :2].T))
        open_x = None
        if kind == "paths":  # towards the corners the lips may be joined by triangles: the slit ends there
            g = graph.tocoo()
            joined = np.zeros(len(points), dtype=bool)
            across = (upper[g.row] & lower[g.col]) | (lower[g.row] & upper[g.col])
            joined[g.row[across]] = True
            xj, mid = points[joined, 0], float(points[fps["2.2"], 0])
            left, right = xj[xj < mid], xj[xj >= mid]
            open_x = (float(left.max()) if len(left) else float(points[lo_rim, 0].min()),
                      float(right.min()) if len(right) else float(points[lo_rim, 0].max()))  # fmt: skip
        faces = _facing_surfaces(points, up, lo, (x[0], x[-1])) if open_x is not None else None
        bands = None
        if kind == "paths":  # the jaw moves a band along each rim as the rim (a lone rim line would be a ridge)
            band = RIM_BAND * depth / LIP_GIVE
            bands = tuple(keep[dist <= band] for keep, dist in (graph_within(graph, up_rim, lower, band),
                                                               graph_within(graph, lo_rim, upper, band)))  # fmt: skip
        ends = False
        if kind == "paths" and corners is not None and len(corners) == 2:
            ends = np.isin(points[lo_rim, 0], corners)
        return cls(up_rim, lo_rim, gap0, ui, ug, li, lg, x, kind, at_corner=ends, open_x=open_x, faces=faces,
                   bands=bands)  # fmt: skip

    def overlap(self, pts: np.ndarray) -> np.ndarray:
        """How far (mm) each lower rim vertex has risen past the upper rim at the same x, where it is now (the
        rims slide sideways against each other when the corners move); 0 where apart (`_overlap`)."""
        flat = np.ascontiguousarray(pts, dtype=np.float64).reshape(-1)
        rims, faces = self._arrays()
        return _overlap(flat, rims, faces, _near(flat, rims, faces))

    def _arrays(self) -> tuple:
        """The kernels' constants (built once): the rims, their rest gap, the corners; the facing vertices and
        how far each lower one is kept below the upper surface and envelope (empty for lips that touch)."""
        at = self.__dict__.get("_arrays_of")
        if at is None:
            corner = np.broadcast_to(np.asarray(self.at_corner, dtype=np.bool_), self.lo_rim.shape).copy()
            rims = (self.up_rim, self.lo_rim, self.gap0, corner, self.kind != "paths")
            none, zero = np.zeros(0, dtype=np.int64), np.zeros(0)
            faces = (none, none, zero, zero, 0.0) if self.faces is None else (
                *self.faces, float(max(self.faces[2].max(), self.faces[3].max())))  # fmt: skip
            at = self.__dict__["_arrays_of"] = (rims, faces)
        return at

    def resolve(self, pts: np.ndarray, points0: np.ndarray, passes: int = 3) -> None:
        """`apply` until the overlap is gone (each pass leaves a few % where the give is < 1)."""
        self.apply(pts, points0, passes)

    def apply(self, pts: np.ndarray, points0: np.ndarray, passes: int = 1) -> float:
        """Resolve the overlap in place, by up to ``passes`` passes while one finds over 0.02 mm: one compiled call
        (`_resolve`; who faces whom is looked up once, the passes move the lips in y only). Returns the largest
        overlap the first pass found (mm)."""
        g = self._give(points0)
        work = pts if pts.flags.c_contiguous else np.ascontiguousarray(pts)  # written through a flat view
        worst = _resolve(work.reshape(-1), passes, *self._arrays(), g) if g is not None else 0.0
        for p in range(passes if g is None else 0):  # no give maps (repeated knots): by np.interp
            o = self.overlap(work)
            found = float(o.max()) if len(o) else 0.0
            worst = found if p == 0 else worst
            if found > 1e-9:
                self.give_by_interp(work, points0, o)
            if found <= 0.02:
                break
        if work is not pts:
            pts[...] = work
        return worst

    def give_by_interp(self, pts: np.ndarray, points0: np.ndarray, o: np.ndarray) -> None:
        """`apply`'s give for the overlap ``o``, spelt out with np.interp (what `_give`'s maps do; tests compare)."""
        rise = np.maximum(0.0, pts[self.lo_rim, 1] - points0[self.lo_rim, 1])  # the lower lip's push upwards
        # the upper lip's push downwards, at each lower rim vertex's x
        fall = np.maximum(0.0, points0[self.up_rim, 1] - pts[self.up_rim, 1])
        if self.kind == "paths":
            fall = np.interp(points0[self.lo_rim, 0], points0[self.up_rim, 0], fall)
        push = np.maximum(rise + fall, 1e-12)
        down, up = o * fall / push, o * rise / push
        if len(self.x_of) > len(o):  # the corners, where the give is 0
            down, up = np.concatenate([[0.0], down, [0.0]]), np.concatenate([[0.0], up, [0.0]])
        pts[self.lo_ids, 1] -= np.interp(points0[self.lo_ids, 0], self.x_of, down) * self.lo_g
        pts[self.up_ids, 1] += np.interp(points0[self.up_ids, 0], self.x_of, up) * self.up_g

    def _give(self, points0: np.ndarray) -> "tuple | None":
        """`give_by_interp`'s interpolations by neutral x as linear maps, built once per neutral face (None where
        np.interp is not linear in its values, as with repeated knots): the frame's budget is a millisecond, and
        np.interp over a lip's thousand vertices, three passes a frame, was a tenth of it."""
        cached = self.__dict__.get("_give_of")
        if cached is not None and cached[0] is points0:
            return cached[1]
        pad = len(self.x_of) > len(self.lo_rim)  # the corners, where the give is 0: their columns drop out
        cols = slice(1, -1) if pad else slice(None)
        maps = [interp_matrix(points0[ids, 0], self.x_of) for ids in (self.lo_ids, self.up_ids)]
        fall = interp_matrix(points0[self.lo_rim, 0], points0[self.up_rim, 0]) if self.kind == "paths" else 0
        give = None
        if all(m is not None for m in [*maps, fall]):
            lo, up = (sp.diags(g) @ m[:, cols] for g, m in ((self.lo_g, maps[0]), (self.up_g, maps[1])))
            knots = [two_knots(m) for m in (fall if self.kind == "paths" else sp.csr_matrix((0, 0)), lo, up)]
            give = (points0[self.lo_rim, 1], points0[self.up_rim, 1], self.kind == "paths", self.lo_ids, self.up_ids,
                    *knots)  # fmt: skip
        self.__dict__["_give_of"] = (points0, give)
        return give


def _facing_surfaces(points: np.ndarray, up: np.ndarray, lo: np.ndarray, span: tuple[float, float]) -> tuple:
    """(upper, lower, keep): each lip's vertices within `FACE_REACH` of the other lip with x in ``span``, and how
    far each lower one is kept below the upper surface: `CLEARANCE`, or less where it was nearer at rest
    (negative where it lay above it: the rule only stops what the FAPs add)."""

    def near(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        d, _ = cKDTree(points[b]).query(points[a])
        inside = (points[a, 0] >= span[0]) & (points[a, 0] <= span[1])
        return a[(d < FACE_REACH) & inside]

    u, lw = near(up, lo), near(lo, up)
    if not len(u) or not len(lw):
        return None
    k, w, total = _facing(points[u, 0], points[u, 2], points[lw, 0], points[lw, 2])
    y_up, has = _heights(points[u, 1], k, w, total), total > 0
    env = _lowest(points[u, 0], points[u, 1], points[lw, 0])
    return (
        u,
        lw,
        np.where(has, np.minimum(CLEARANCE, y_up - points[lw, 1]), 0.0),
        np.minimum(CLEARANCE, env - points[lw, 1]),
    )


def lips_for(d) -> "LipContact | None":
    """The lip contact rule of deformer ``d`` (None without both lip groups)."""
    rig = d.rig
    if "upper_lip" not in rig.groups or "lower_lip" not in rig.groups:
        return None
    depth = LIP_GIVE * 1024.0 * float(rig.fapu.MNS)
    fps = rig.feature_points
    ends = [fps[k] for k in ("2.4", "2.5") if k in fps]
    return LipContact.build(d.points0, np.asarray(d.face.triangles), d.mask("upper_lip"), d.mask("lower_lip"),
                            depth, LIP_TOUCH * depth / LIP_GIVE, d.points0[ends, 0] if len(ends) == 2 else None,
                            fps)  # fmt: skip


def rim_paths(points: np.ndarray, graph: sp.csr_matrix, upper: np.ndarray, lower: np.ndarray,
              fps: dict[str, int]) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(upper rim, lower rim) of lips apart at rest: each the cheapest path over its own lip's mesh (the mouth
    corners 2.4/2.5 allowed to both) through its inner-contour points, an edge costing its length times
    (1 + its distance to the other lip / `RIM_STIFF`)."""

    def path(own: np.ndarray, other: np.ndarray, via: tuple[str, ...]) -> np.ndarray:
        keep = own.copy()
        keep[[fps[k] for k in via]] = True
        near, _ = cKDTree(points[other]).query(points)
        g = graph.tocoo()
        m = keep[g.row] & keep[g.col]
        r, c = g.row[m], g.col[m]
        w = sp.csr_matrix((g.data[m] * (1.0 + 0.5 * (near[r] + near[c]) / RIM_STIFF), (r, c)), shape=graph.shape)
        out = [fps[via[0]]]
        for a, b in zip(via[:-1], via[1:]):
            _, pred = dijkstra(w, directed=False, indices=fps[a], return_predecessors=True)
            seg = [fps[b]]
            while seg[-1] != fps[a] and seg[-1] >= 0:
                seg.append(int(pred[seg[-1]]))
            out += seg[::-1][1:]
        return np.unique(np.array(out, dtype=np.int64))

    return path(upper, lower, UPPER_CONTOUR), path(lower, upper, LOWER_CONTOUR)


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


#: How far (mm, along the mesh) around the triangles that join the lips each muscle's weights are blended.
#: Two rings of vertices, as before, were 0.1 mm at the ICT head's mouth corners (its triangles there are
#: 0.06-1.3 mm): the blend then bent the weights within a fraction of a millimetre.
WEB_REACH = 5.0
#: Within this distance (mm) of a feature point on the joined sheet the muscles' own weights stay, so that
#: the point still moves by its FAP's value (the key invariant). A lone pinned vertex in the blend was a
#: spike: the ICT head's inner corner moved 0.3 mm further than vertices 0.06 mm beside it (flips in joy, CH,
#: RR, oh, ou and corners up 200). 1 mm cut through the ICT corner's cluster of tiny triangles (0.9 mm kept
#: beside 1.1 mm blended: folds in CH and ou); 1.25-1.5 mm still folded, 2 mm lost stretch's −120.
FP_KEEP = 1.75


def joined_sheet(points: np.ndarray, tris: np.ndarray, up: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """Lip vertices (N,) within `WEB_REACH` mm along the mesh of the triangles that join the two lips."""
    mixed = up[tris].any(axis=1) & lo[tris].any(axis=1)
    if not mixed.any():
        return np.zeros(len(points), dtype=bool)
    dist = graph_distance(edge_graph(points, tris), np.unique(tris[mixed]), WEB_REACH)
    return np.isfinite(dist) & (up | lo)


def blend_web(d, names: "list[str] | None" = None) -> None:
    """Where triangles join the two lips (the ICT head's corners, its lips apart in the middle), each muscle's
    weights are made harmonic (`model.cotan_laplacian`) within `WEB_REACH` of those triangles, except within
    `FP_KEEP` of a feature point, where they stay as the muscle made them.

    Why: the lip groups split that joined sheet by height, and the rules of one lip's muscles leave the other
    lip alone, so a lower-lip FAP (raise_b_lip_lm_o, push_b_lip) moved the sheet's lower vertices and not
    the upper ones beside them and turned its triangles over (FF). Blended, the sheet shears across its
    width. A harmonic blend keeps equal FAPs moving it evenly (the columns' sum stays the sum). Edits
    ``d._contrib`` in place (only the muscles ``names``, if given); a face whose lips no triangle joins is left
    as it is."""
    from dataclasses import replace  # noqa: PLC0415

    from scipy.sparse.linalg import splu  # noqa: PLC0415

    tris = np.asarray(d.face.triangles)
    p0 = d.points0
    web = joined_sheet(p0, tris, d.mask("upper_lip"), d.mask("lower_lip"))
    if not web.any():
        return
    for v in [v for v in d.rig.feature_points.values() if web[v]]:
        web &= np.linalg.norm(p0 - p0[v], axis=1) >= FP_KEEP
    free = np.nonzero(web)[0]
    lap = model.cotan_laplacian(p0, tris)
    edge = np.unique(lap[free].indices)
    bound = edge[~web[edge]]
    solve = splu(lap[free][:, free].tocsc())
    coupling = lap[free][:, bound]
    for name, contribs in d._contrib.items():
        if names is not None and name not in names:
            continue
        for i, c in enumerate(contribs):
            full = np.zeros(d.n)
            full[c.idx] = c.w
            if not full[bound].any() and not full[free].any():
                continue
            full[free] = np.clip(solve.solve(-(coupling @ full[bound])), 0.0, 1.0)
            keep = np.nonzero(full > 1e-9)[0]
            contribs[i] = replace(c, idx=keep, w=full[keep])


# The frame's kernels, compiled (numba): the contact rule is a few hundred vertices a frame, where ~40 numpy calls
# and a k-d tree built on the moved lips cost 0.5 ms of a 1 ms frame in their overheads alone.


@kernel
def _facing(xu: np.ndarray, zu: np.ndarray, xl: np.ndarray, zl: np.ndarray) -> tuple:
    """Each lower vertex's three nearest upper vertices in (x, z) within `FACE_REACH`, nearest first: (indices
    into the upper ones, inverse-distance weights, their sum; 0 where none was that near). By a window of the
    upper vertices sorted by x."""
    nu = len(xu)
    order = _arg_sort(xu)
    k = np.full((len(xl), 3), max(nu - 1, 0))
    w = np.zeros((len(xl), 3))
    total = np.zeros(len(xl))
    s = 0
    for i in range(len(xl)):
        while s > 0 and xu[order[s - 1]] >= xl[i] - FACE_REACH:
            s -= 1
        while s < nu and xu[order[s]] < xl[i] - FACE_REACH:
            s += 1
        for t in range(s, nu):
            j = order[t]
            if xu[j] > xl[i] + FACE_REACH:
                break
            dx, dz = xu[j] - xl[i], zu[j] - zl[i]
            d = math.sqrt(dx * dx + dz * dz)
            if not d < FACE_REACH:
                continue
            wd = 1.0 / (d + 0.05)
            slot = 3
            while slot > 0 and (w[i, slot - 1] == 0.0 or wd > w[i, slot - 1]):  # nearer: larger weight
                slot -= 1
            for m in range(2, slot, -1):
                k[i, m], w[i, m] = k[i, m - 1], w[i, m - 1]
            if slot < 3:
                k[i, slot], w[i, slot] = j, wd
        total[i] = w[i, 0] + w[i, 1] + w[i, 2]
    return k, w, total


@kernel
def _heights(y_up: np.ndarray, k: np.ndarray, w: np.ndarray, total: np.ndarray) -> np.ndarray:
    """The weighted mean of the facing upper heights over each lower vertex (`_facing`)."""
    out = np.empty(len(k))
    for i in range(len(k)):
        out[i] = (w[i, 0] * y_up[k[i, 0]] + w[i, 1] * y_up[k[i, 1]] + w[i, 2] * y_up[k[i, 2]]) / max(total[i], 1e-12)
    return out


@kernel
def _lowest(x_up: np.ndarray, y_up: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The upper vertices' lowest height per 0.5-mm bin of their x, joined (np.interp over the bins' middles),
    at each of ``x``."""
    first = math.floor(x_up.min() / 0.5)
    low = np.full(int(math.floor(x_up.max() / 0.5) - first) + 1, np.inf)
    for i in range(len(x_up)):
        b = int(math.floor(x_up[i] / 0.5) - first)
        low[b] = min(low[b], y_up[i])
    middle, n = np.empty(len(low)), 0
    for b in range(len(low)):  # the bins that hold a vertex
        if low[b] < np.inf:
            middle[n], low[n] = (b + 0.5) * 0.5 + first * 0.5, low[b]
            n += 1
    out = np.empty(len(x))
    for i in range(len(x)):
        out[i] = _interp(x[i], middle[:n], low[:n])
    return out


@kernel
def _near(flat: np.ndarray, rims: tuple, faces: tuple) -> tuple:
    """Who faces whom in the flat points: the upper rim in x order, and for lips that meet over an area each
    lower facing vertex's nearest upper ones (`_facing`) and nearest lower rim vertex by x. All the rule needs
    of x and z, which its passes keep (they move the lips in y only), so a frame looks them up once."""
    up_rim, lo_rim, up, lo = rims[0], rims[1], faces[0], faces[1]
    xu, lo_rim_x, x_up, x_lo = _at(flat, up_rim, 0), _at(flat, lo_rim, 0), _at(flat, up, 0), _at(flat, lo, 0)
    order = _arg_sort(xu)
    k, w, total = _facing(x_up, _at(flat, up, 2), x_lo, _at(flat, lo, 2))
    # the nearest of the lower rim (sorted by x at rest) to each lower facing vertex, as numpy finds it (its
    # search guesses from the previous key: where the rim folds, the answer depends on it)
    rim_of_lo = _search_sorted(lo_rim_x, x_lo)
    for i in range(len(lo)):
        j = min(max(rim_of_lo[i], 1), len(lo_rim_x) - 1)
        rim_of_lo[i] = j - 1 if abs(lo_rim_x[j - 1] - x_lo[i]) <= abs(lo_rim_x[j] - x_lo[i]) else j
    return up_rim[order], xu[order], lo_rim_x, k, w, total, rim_of_lo, x_up, x_lo


@kernel
def _overlap(flat: np.ndarray, rims: tuple, faces: tuple, near: tuple) -> np.ndarray:
    """`LipContact.overlap` in the flat points, with `_near`'s look-up."""
    up_rim, lo_rim, gap0, at_corner, paired = rims
    up, lo, keep, keep_env, keep_most = faces
    up_sorted, up_x, lo_rim_x, k, w, total, rim_of_lo, x_up, x_lo = near
    y_up_rim, y_lo, y_up = _at(flat, up_sorted, 1), _at(flat, lo, 1), _at(flat, up, 1)
    o = np.zeros(len(lo_rim))
    for i in range(len(lo_rim)):
        y = flat[3 * lo_rim[i] + 1]
        above = y - _interp(lo_rim_x[i], up_x, y_up_rim)
        if paired:  # paired rims: the partner's own height counts too
            above = max(above, y - flat[3 * up_rim[i] + 1])
        if not at_corner[i]:  # the rims end at the corners, where the lips always meet
            o[i] = max(0.0, above - gap0[i])
    # lips that meet over an area: the deepest crossing near each rim vertex's x (unless no lower vertex reaches
    # the upper lip); and below the upper lip's lowest point at its x, whatever the depth (seen from the front)
    if len(lo) and y_lo.max() + keep_most > y_up.min():
        y_surface, lowest = _heights(y_up, k, w, total), _lowest(x_up, y_up, x_lo)
        for i in range(len(lo)):
            cross = y_lo[i] - y_surface[i] + keep[i] if total[i] > 0 else 0.0
            cross = max(cross, y_lo[i] - lowest[i] + keep_env[i])
            if not at_corner[rim_of_lo[i]]:
                o[rim_of_lo[i]] = max(o[rim_of_lo[i]], cross)
    return o


@kernel
def _pass(flat: np.ndarray, rims: tuple, faces: tuple, near: tuple, give: tuple) -> float:
    """One pass of `LipContact.apply` in the flat points (in place): each lip pushes the other back by its own
    share of the overlap, spread from its rim by the neutral x (`LipContact._give`'s maps). The largest
    overlap found (mm)."""
    o = _overlap(flat, rims, faces, near)
    worst = o.max() if len(o) else 0.0
    if worst <= 1e-9:
        return 0.0
    up_rim, lo_rim = rims[0], rims[1]
    lo_rim_y0, up_rim_y0, has_fall, lo_ids, up_ids, fall_map, lo_map, up_map = give
    rise, fall = np.empty(len(lo_rim)), np.empty(len(up_rim))
    for i in range(len(lo_rim)):  # the lower lip's push upwards
        rise[i] = max(flat[3 * lo_rim[i] + 1] - lo_rim_y0[i], 0.0)
    for i in range(len(up_rim)):  # the upper lip's, at each lower rim vertex's x
        fall[i] = max(up_rim_y0[i] - flat[3 * up_rim[i] + 1], 0.0)
    if has_fall:
        fall = _two(fall_map, fall)
    down, up = np.empty(len(o)), np.empty(len(o))
    for i in range(len(o)):
        share = o[i] / max(rise[i] + fall[i], 1e-12)
        down[i], up[i] = share * fall[i], share * rise[i]
    down, up = _two(lo_map, down), _two(up_map, up)
    for i in range(len(lo_ids)):
        flat[3 * lo_ids[i] + 1] -= down[i]
    for i in range(len(up_ids)):
        flat[3 * up_ids[i] + 1] += up[i]
    return worst


@kernel
def _resolve(flat: np.ndarray, passes: int, rims: tuple, faces: tuple, give: tuple) -> float:
    """`LipContact.apply` in the flat points; the first pass's largest overlap."""
    near = _near(flat, rims, faces)
    first = 0.0
    for p in range(passes):
        worst = _pass(flat, rims, faces, near, give)
        first = worst if p == 0 else first
        if worst <= 0.02:
            break
    return first


# Their helpers live here: numba's cache of a kernel misses changes to functions of other modules that it calls.


@kernel(inline="always")
def _interp(x: float, xp: np.ndarray, fp: np.ndarray) -> float:
    """np.interp at one ``x`` (``xp`` increasing), with its arithmetic."""
    j, hi = 0, len(xp)  # the last j with xp[j] <= x
    if x < xp[0]:
        return fp[0]
    while hi - j > 1:
        mid = (j + hi) // 2
        if xp[mid] <= x:
            j = mid
        else:
            hi = mid
    return fp[j] if j == len(xp) - 1 else (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]) * (x - xp[j]) + fp[j]


@kernel
def _search_sorted(a: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """np.searchsorted(a, keys) as numpy finds it: each search starts from the previous key's bounds, so where
    ``a`` is not sorted (a lip rim folded by extreme FAPs) the answer is numpy's too."""
    out = np.empty(len(keys), dtype=np.int64)
    lo, hi, n = 0, len(a), len(a)
    for i in range(len(keys)):
        if i and keys[i - 1] < keys[i]:
            hi = n
        else:
            lo, hi = 0, min(hi + 1, n)
        while lo < hi:
            mid = lo + ((hi - lo) >> 1)
            lo, hi = (mid + 1, hi) if a[mid] < keys[i] else (lo, mid)
        out[i] = lo
    return out


@kernel
def _arg_sort(x: np.ndarray) -> np.ndarray:
    """Indices sorting ``x``, stable (an insertion sort: the lips' few hundred x stay almost in order)."""
    order = np.arange(len(x))
    for i in range(1, len(x)):
        j, o = i, order[i]
        while j > 0 and x[order[j - 1]] > x[o]:
            order[j], j = order[j - 1], j - 1
        order[j] = o
    return order


@kernel(inline="always")
def _at(flat: np.ndarray, ids: np.ndarray, axis: int) -> np.ndarray:
    """Coordinate ``axis`` of the vertices ``ids`` in the flat points."""
    out = np.empty(len(ids))
    for i in range(len(ids)):
        out[i] = flat[3 * ids[i] + axis]
    return out


@kernel(inline="always")
def _two(m: tuple, v: np.ndarray) -> np.ndarray:
    """A `two_knots` map (muscles.model) times ``v``: v[j0]·w0 + v[j1]·w1."""
    j0, j1, w0, w1 = m
    out = np.empty(len(j0))
    for i in range(len(j0)):
        out[i] = v[j0[i]] * w0[i] + v[j1[i]] * w1[i]
    return out
