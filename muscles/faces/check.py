"""`fba face check`: does a face tear, fold or show through itself in the poses people use?

Three defects, each measured against the neutral face (what is already wrong at rest is the face's, not the
rig's, and is reported apart):

* **flipped triangles**: a skin or lip triangle whose normal turns more than 90° from its neutral normal
  (the skin folded over itself); eyeballs, teeth, tongue and the mouth interior are left out;
* **lid–eyeball penetration**: a lid vertex closer to the eye's pivot than the eye's surface in that
  direction plus `LID_MARGIN`, measured in the eye's own rest frame (it turns, thrusts and rides on the
  head), so an eye that is no sphere (a cornea's bulge, an off-centre pivot) is measured as it is;
* **lip interpenetration**: across the mouth, how far a lower-lip vertex lies above the upper lip's lower
  envelope at its x (the lowest upper-lip vertex of each 0.5 mm bin, joined), beyond what the neutral face
  has, in mm — counted only for a vertex that has passed from outside the upper lip's surface to inside it
  (seen from the front, a lower lip behind an upper lip that hangs over it, as the ICT head's does beside
  its corners, rises above the envelope without touching the upper lip).

`fold_free_ranges` sweeps each FAP alone from 0 to each end of the standard's range and finds where the first
defect appears (bisected to a few units). `python -m muscles.rig_build` stores the result with the rig
(``Rig.fold_free``), so a slider can default to the span where the face holds together.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from codec.faps import FAPS, fap
from codec.highlevel import EXPRESSIONS, VISEMES
from muscles.lids import EyeSurface
from muscles.rig import RIGID_GROUPS

#: Lids keep this far (mm) outside the eyeball's sphere.
LID_MARGIN = 0.1
#: Lip overlap (mm) below which the lips count as touching, not passing through each other.
LIP_TOLERANCE = 0.05
#: Width (mm) of the x bins whose lowest upper-lip vertices make the upper lip's envelope (about half the
#: lips' vertex spacing, so the envelope follows the rim vertex by vertex).
LIP_BIN = 0.5
#: Groups whose triangles are not skin: rigid parts, the inside of the mouth, and an imported head's hair
#: cards and eye shells (the ICT head's lashes and its eyes' wet films; groups a face lacks are skipped).
NOT_SKIN = (*RIGID_GROUPS, "tongue", "mouth_interior", "gums_upper", "gums_lower", "eye_shells",
            "lashes_upper_l", "lashes_upper_r", "lashes_lower_l", "lashes_lower_r")  # fmt: skip
#: Coarse steps over each half of a FAP's range, then bisection steps.
SWEEP_STEPS = 16
BISECT_STEPS = 7
DEG = np.pi / 180.0


@dataclass
class Defects:
    """What is wrong with one pose: counts and depths (mm)."""

    flipped: int = 0
    flipped_lips: int = 0
    lid_vertices: int = 0
    lid_depth: float = 0.0
    lip_depth: float = 0.0

    @property
    def fold_free(self) -> bool:
        """No fold and no lid in the eye: what a FAP's fold-free range asks. Lip contact is left out: at rest
        the lips touch, so any lip FAP that closes them would end its range at 0 (contact is the lip rule's)."""
        return self.flipped == 0 and self.lid_vertices == 0

    @property
    def ok(self) -> bool:
        return self.flipped == 0 and self.lid_vertices == 0 and self.lip_depth <= LIP_TOLERANCE

    def to_dict(self) -> dict:
        return {"flipped_triangles": self.flipped, "flipped_lip_triangles": self.flipped_lips,
                "lid_vertices_in_eyeball": self.lid_vertices, "lid_depth_mm": round(self.lid_depth, 3),
                "lip_overlap_mm": round(self.lip_depth, 3), "ok": self.ok}  # fmt: skip


@dataclass
class _Eye:
    eyeball: np.ndarray  # vertex ids of the rigid eye (eyeball, iris, pupil), used to follow it
    pivot: np.ndarray
    shape: EyeSurface  # the eye's surface by direction, as the deformer's lid slide sees it
    lids: np.ndarray  # lid vertices outside the surface + margin at rest
    lids_inside_at_rest: int

    def surface(self, rel: np.ndarray) -> np.ndarray:
        """The eye's radius towards each of ``rel`` (rest frame, from the pivot)."""
        return self.shape.radius(rel)


@dataclass
class FaceChecker:
    """Measures `Defects` of posed vertex arrays of one face (built once from the deformer's neutral face)."""

    deformer: object
    margin: float = LID_MARGIN
    limits: list[str] = field(default_factory=list)  # what this face's geometry does not let us check

    def __post_init__(self) -> None:
        d = self.deformer
        rig, face = d.rig, d.face
        p0 = d.points0
        tris = np.asarray(face.triangles, dtype=np.int64)
        not_skin = np.zeros(d.n, dtype=bool)
        for g in NOT_SKIN:
            not_skin |= d.mask(g)
        skin = ~not_skin[tris].any(axis=1)
        n0 = self._normals(p0, tris)
        area = np.linalg.norm(n0, axis=1)
        skin &= area > 1e-9 * max(float(np.median(area)), 1e-12)  # degenerate triangles have no orientation
        self.tris = tris[skin]
        self.n0 = n0[skin]
        lips = d.mask("upper_lip") | d.mask("lower_lip")
        self.tri_is_lip = lips[self.tris].any(axis=1)
        self._vert_tris = None
        if not lips.any():
            self.limits.append("no upper_lip / lower_lip groups: lip interpenetration not checked")
        self.eyes: list[_Eye] = []
        for key, eye in rig.eyes.items():
            s = key[-1]
            ball = np.unique(np.concatenate([rig.groups[g] for g in eye.groups if g in rig.groups]))
            if f"eyeball_{s}" not in rig.groups or not eye.lid_groups:
                self.limits.append(f"{key}: no eyeball or lid groups: lid penetration not checked")
                continue
            pivot = np.asarray(eye.pivot, float)
            e = _Eye(ball, pivot, EyeSurface(p0[ball] - pivot), ball[:0], 0)
            lids = np.unique(np.concatenate([rig.groups[g] for g in eye.lid_groups]))
            lrel = p0[lids] - pivot
            out = np.linalg.norm(lrel, axis=1) >= e.surface(lrel) + self.margin
            e.lids, e.lids_inside_at_rest = lids[out], int((~out).sum())
            self.eyes.append(e)
            if (~out).any():
                self.limits.append(f"{key}: {int((~out).sum())} lid vertices lie inside the eyeball (+{self.margin} mm)"
                                   " at rest; they are left out")  # fmt: skip
        if not rig.eyes:
            self.limits.append("no rigid eyes: lid penetration not checked")
        self._lips = None
        up, lo = d.mask("upper_lip"), d.mask("lower_lip")
        fps = rig.feature_points
        if up.any() and lo.any():
            corners = [p0[fps[k], 0] for k in ("2.4", "2.5", "8.3", "8.4") if k in fps]
            xs = p0[up | lo, 0]
            x_lo, x_hi = (min(corners), max(corners)) if len(corners) >= 2 else (xs.min(), xs.max())
            # the bins stop short of the corners, where the two lips meet by construction, and of the parts
            # where triangles join the lips (the ICT head's towards its corners): there the lips are one sheet,
            # which cannot pass through itself without folding (the flip count sees that), and comparing heights
            # at one x compares the sheet with itself once the corners move sideways
            inset = 0.1 * (x_hi - x_lo)
            x_lo, x_hi = _open_slit(p0, tris, up, lo, x_lo + inset, x_hi - inset)
            if x_hi - x_lo < 2 * LIP_BIN:
                self.limits.append("the lips are joined by triangles all along: lip crossing shows as folds")
            edges = np.arange(x_lo, x_hi + LIP_BIN, LIP_BIN)
            span = (p0[:, 0] >= x_lo) & (p0[:, 0] <= x_hi)  # compared by where each vertex is at rest
            self._lips = (np.nonzero(up & span)[0], np.nonzero(lo & span)[0], edges)
            self._lip0 = None
            self._lip0 = self._lip_overlap(p0)
            # each lower-lip vertex's side of the upper lip's surface at rest (≥ 0: outside or on it), see `lip_overlap`
            self._up_tris = tris[up[tris].all(axis=1)]
            lo_ids = self._lips[1]
            self._side0 = self._side_of_upper(p0, lo_ids) if len(self._up_tris) else np.full(len(lo_ids), -1.0)

    # ------------------------------------------------------------------------------------------ measures
    @staticmethod
    def _normals(p: np.ndarray, tris: np.ndarray) -> np.ndarray:
        a = p[tris[:, 0]]
        return np.cross(p[tris[:, 1]] - a, p[tris[:, 2]] - a)

    def flipped(self, pts: np.ndarray, subset: np.ndarray | None = None) -> tuple[int, int]:
        """(flipped skin triangles, of which on the lips); ``subset`` limits the test to some triangles."""
        tris, n0, lip = (
            (self.tris, self.n0, self.tri_is_lip)
            if subset is None
            else (self.tris[subset], self.n0[subset], self.tri_is_lip[subset])
        )
        bad = np.einsum("ij,ij->i", self._normals(pts, tris), n0) < 0
        return int(bad.sum()), int((bad & lip).sum())

    def fold_depth(self, pts: np.ndarray, subset: np.ndarray | None = None) -> float:
        """How far a pose is from `Defects.fold_free`, 0 when it is: over the flipped skin triangles, how far
        past 90° each turned (−cos, 0…1), plus 1 per lid vertex in the eye. Continuous, so a fit can tell
        which FAP to pull back to unfold a pose (`muscles.fidelity.fit`); ``subset`` limits the triangles."""
        cos = self.turn_cosines(pts, subset)
        return float(np.maximum(-cos, 0.0).sum()) + self.lid_penetration(pts)[0]

    def turn_cosines(self, pts: np.ndarray, subset: np.ndarray | None = None) -> np.ndarray:
        """Per skin triangle (or of ``subset``), the cosine of the angle its normal turned from rest."""
        tris, n0 = (self.tris, self.n0) if subset is None else (self.tris[subset], self.n0[subset])
        n = self._normals(pts, tris)
        return np.einsum("ij,ij->i", n, n0) / np.maximum(np.linalg.norm(n, axis=1) * np.linalg.norm(n0, axis=1),
                                                         1e-300)  # fmt: skip

    def lid_penetration(self, pts: np.ndarray) -> tuple[int, float]:
        """(lid vertices inside eyeball + margin, deepest of them in mm)."""
        count, depth = 0, 0.0
        for e in self.eyes:
            if not len(e.lids):
                continue
            r, c0, c1 = _rigid(self.deformer.points0[e.eyeball], pts[e.eyeball])
            rel = (pts[e.lids] - c1) @ r + c0 - e.pivot  # into the eye's rest frame, from its pivot
            inside = e.surface(rel) + self.margin - np.linalg.norm(rel, axis=1)
            hit = inside > 1e-6
            count += int(hit.sum())
            if hit.any():
                depth = max(depth, float(inside[hit].max()))
        return count, depth

    def iris_showing(self, pts: np.ndarray) -> int:
        """How many iris and pupil vertices a viewer straight in front (along +z) would see: not behind a
        skin triangle. 0 with the lids closed means no iris shows through them."""
        rig = self.deformer.rig
        tri_xy = pts[self.tris][:, :, :2]
        seen = 0
        for key in rig.eyes:
            s = key[-1]
            ids = [rig.groups[g] for g in (f"iris_{s}", f"pupil_{s}") if g in rig.groups]
            if not ids:
                continue
            q = pts[np.unique(np.concatenate(ids))]
            lo, hi = q[:, :2].min(axis=0), q[:, :2].max(axis=0)
            near = np.nonzero((tri_xy.max(axis=1) >= lo).all(axis=1) & (tri_xy.min(axis=1) <= hi).all(axis=1))[0]
            covered = np.zeros(len(q), dtype=bool)
            for chunk in np.array_split(near, max(1, len(near) // 256)):
                t = pts[self.tris[chunk]]  # (T,3,3)
                a, b, c = t[:, 0], t[:, 1], t[:, 2]
                v0, v1 = b[:, :2] - a[:, :2], c[:, :2] - a[:, :2]
                den = v0[:, 0] * v1[:, 1] - v0[:, 1] * v1[:, 0]
                ok = np.abs(den) > 1e-12
                if not ok.any():
                    continue
                a, b, c, v0, v1, den = a[ok], b[ok], c[ok], v0[ok], v1[ok], den[ok]
                d = q[:, None, :2] - a[None, :, :2]  # (Q,T,2)
                u = (d[..., 0] * v1[:, 1] - d[..., 1] * v1[:, 0]) / den
                v = (v0[:, 0] * d[..., 1] - v0[:, 1] * d[..., 0]) / den
                inside = (u >= 0) & (v >= 0) & (u + v <= 1)
                z = a[:, 2] + u * (b[:, 2] - a[:, 2]) + v * (c[:, 2] - a[:, 2])
                covered |= (inside & (z > q[:, None, 2] + 1e-6)).any(axis=1)
            seen += int((~covered).sum())
        return seen

    def _lip_overlap(self, pts: np.ndarray) -> np.ndarray:
        """Per lower-lip vertex: its height above the upper lip's lower envelope at its x (−inf outside the
        compared span). The envelope runs through the upper lip's lowest vertex of each bin, so lips that
        touch along a sloping line (the corners raised or lowered) count as touching, not crossing."""
        up, lo, edges = self._lips
        bu = np.digitize(pts[up, 0], edges)
        inner = (bu > 0) & (bu < len(edges))
        up, bu = up[inner], bu[inner]
        out = np.full(len(lo), -np.inf)
        if len(up) < 2:
            return out
        order = np.lexsort((pts[up, 1], bu))  # by bin, then height: the first of each bin is its lowest
        first = order[np.unique(bu[order], return_index=True)[1]]
        ex, ey = pts[up[first], 0], pts[up[first], 1]
        s = np.argsort(ex)
        ex, ey = ex[s], ey[s]
        x = pts[lo, 0]
        inside = (x >= ex[0]) & (x <= ex[-1])
        out[inside] = pts[lo[inside], 1] - np.interp(x[inside], ex, ey)
        return out

    def lip_overlap(self, pts: np.ndarray) -> float:
        """How far (mm) the lower lip reaches above the upper lip at the same x, beyond the neutral face's, where
        it has passed through the upper lip's surface."""
        if self._lips is None:
            return 0.0
        over = self._lip_overlap(pts)
        extra = over - np.maximum(self._lip0, 0.0)
        cand = np.nonzero(np.isfinite(extra) & (extra > 0.0) & (self._side0 >= -1e-9))[0]
        if len(cand):  # above the envelope but still outside the upper lip's surface: behind it, not through it
            extra[cand[self._side_of_upper(pts, self._lips[1][cand]) >= -1e-9]] = 0.0
        extra = extra[np.isfinite(extra)]
        return float(max(0.0, extra.max())) if len(extra) else 0.0

    def _side_of_upper(self, pts: np.ndarray, ids: np.ndarray, k: int = 12) -> np.ndarray:
        """Signed distance (mm) of vertices ``ids`` from the upper lip's surface in ``pts``: along the normal of
        the nearest upper-lip triangle (of the ``k`` with the nearest centres, not one of the vertex's own), > 0
        outside the lip."""
        from scipy.spatial import cKDTree  # noqa: PLC0415

        t = self._up_tris
        a, b, c = pts[t[:, 0]], pts[t[:, 1]], pts[t[:, 2]]
        _, near = cKDTree((a + b + c) / 3.0).query(pts[ids], k=min(k, len(t)))
        near = near.reshape(len(ids), -1)
        p = pts[ids][:, None, :]
        q = closest_on_triangles(p, a[near], b[near], c[near])
        d = np.linalg.norm(p - q, axis=2)
        d[(t[near] == np.asarray(ids)[:, None, None]).any(axis=2)] = np.inf  # not the vertex's own triangles
        best = np.argmin(d, axis=1)
        rows = np.arange(len(ids))
        n = np.cross(b[near] - a[near], c[near] - a[near])[rows, best]
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        return np.einsum("ij,ij->i", p[:, 0] - q[rows, best], n)

    def defects(self, pts: np.ndarray, subset: np.ndarray | None = None,
                unturned: np.ndarray | None = None) -> Defects:  # fmt: skip
        """The defects of one pose; ``unturned``: the same pose without the head rotation, in which the lips
        are compared (up and down are the face's own, not the world's)."""
        f, fl = self.flipped(pts, subset)
        n, depth = self.lid_penetration(pts)
        return Defects(f, fl, n, depth, self.lip_overlap(pts if unturned is None else unturned))

    def triangles_moved_by(self, pts: np.ndarray) -> np.ndarray:
        """Indices (into the skin triangles) of triangles with a vertex that moved in ``pts``."""
        moved = np.any(np.abs(pts - self.deformer.points0) > 1e-9, axis=1)
        return np.nonzero(moved[self.tris].any(axis=1))[0]


def closest_on_triangles(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """The closest point to ``p`` on each triangle (a, b, c) (arrays broadcast over leading axes, last axis 3):
    the point's projection where it falls inside, else the closest point of the nearest edge."""
    ab, ac = b - a, c - a
    n = np.cross(ab, ac)
    nn = np.maximum(np.einsum("...i,...i", n, n), 1e-30)
    ap = p - a
    # barycentric coordinates of the projection
    v = np.einsum("...i,...i", np.cross(ap, ac), n) / nn
    w = np.einsum("...i,...i", np.cross(ab, ap), n) / nn
    inside = (v >= 0) & (w >= 0) & (v + w <= 1)
    best = a + v[..., None] * ab + w[..., None] * ac
    dist = np.where(inside, np.linalg.norm(p - best, axis=-1), np.inf)
    for s, e in ((a, b), (b, c), (c, a)):
        se = e - s
        t = np.clip(np.einsum("...i,...i", p - s, se) / np.maximum(np.einsum("...i,...i", se, se), 1e-30), 0, 1)
        q = s + t[..., None] * se
        dq = np.linalg.norm(p - q, axis=-1)
        closer = dq < dist
        best = np.where(closer[..., None], q, best)
        dist = np.where(closer, dq, dist)
    return best


def _open_slit(p0: np.ndarray, tris: np.ndarray, up: np.ndarray, lo: np.ndarray, x0: float,
               x1: float) -> tuple[float, float]:  # fmt: skip
    """The part of [x0, x1] around the mouth's middle where no triangle joins the two lips."""
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    across = (up[e[:, 0]] & lo[e[:, 1]]) | (lo[e[:, 0]] & up[e[:, 1]])
    xj = p0[np.unique(e[across]), 0]
    mid = 0.5 * (x0 + x1)
    left, right = xj[xj < mid], xj[xj >= mid]
    return (max(x0, float(left.max())) if len(left) else x0), (min(x1, float(right.min())) if len(right) else x1)


def _rigid(ball0: np.ndarray, ball: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The eye's rigid motion (Kabsch) from its rest vertices: (R, c0, c1) with ball ≈ (ball0 − c0) Rᵀ + c1."""
    c0, c1 = ball0.mean(axis=0), ball.mean(axis=0)
    u, _, vt = np.linalg.svd((ball0 - c0).T @ (ball - c1))
    dfix = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    return (u @ dfix @ vt).T, c0, c1


# ------------------------------------------------------------------------------------------------ poses
def named_poses(rig, points0: np.ndarray) -> dict[str, np.ndarray]:
    """The poses the check must pass: every library expression and viseme at full intensity, and the
    single motions people use most (jaw open 600, lids closed, corners up 200, inner brows up 250, head
    yaw ±30° and pitch ±20°)."""
    from muscles.resolve import resolve_pose  # noqa: PLC0415

    poses: dict[str, np.ndarray] = {}
    for e in EXPRESSIONS[1:]:
        poses[e.name] = resolve_pose(expression=(e.number, 63, 0, 0))
    for v in VISEMES[1:]:
        poses[v.name] = resolve_pose(viseme=(v.number, 0, 63))

    def one(**vals: float) -> np.ndarray:
        f = np.zeros(68)
        for k, x in vals.items():
            f[fap(k).number - 1] = x
        return f

    poses["open_jaw 600"] = one(open_jaw=600)
    closed = eyes_closed_value(rig, points0)
    poses[f"eyes closed ({closed})"] = one(close_t_l_eyelid=closed, close_t_r_eyelid=closed)
    poses["corners up 200"] = one(raise_l_cornerlip=200, raise_r_cornerlip=200, raise_l_cornerlip_o=200,
                                  raise_r_cornerlip_o=200)  # fmt: skip
    poses["inner brows up 250"] = one(raise_l_i_eyebrow=250, raise_r_i_eyebrow=250)
    au = 1e-5  # AU in radians
    for deg in (30, -30):
        poses[f"head yaw {deg:+d}°"] = one(head_yaw=deg * DEG / au)
    for deg in (20, -20):
        poses[f"head pitch {deg:+d}°"] = one(head_pitch=deg * DEG / au)
    return poses


def eyes_closed_value(rig, points0: np.ndarray) -> int:
    """The close_t_*_eyelid value (IRISD units) that brings the upper lid's centre down to the lower one's."""
    fps = rig.feature_points
    unit = rig.fapu["IRISD"]
    vals = []
    for up, lo in (("3.1", "3.3"), ("3.2", "3.4")):
        if up in fps and lo in fps:
            vals.append((points0[fps[up], 1] - points0[fps[lo], 1]) / unit)
    return int(round(max(vals))) if vals else 1024


# ------------------------------------------------------------------------------------------------ sweep
def fold_free_ranges(deformer, checker: FaceChecker | None = None,
                     steps: int = SWEEP_STEPS) -> dict[int, tuple[int, int]]:  # fmt: skip
    """{FAP number: (lo, hi)} in FAP units: the span around 0 where that FAP alone folds no skin triangle and
    pushes no lid into the eye (`Defects.fold_free`).

    Each supported FAP goes from 0 towards each end of the range the program accepts (`Fap.accepted_range`: the
    standard's, or a real decoder's where wider, as thrust_jaw's −600, so a slider's span covers it too) in
    ``steps`` steps; between the last clean and the first bad step the limit is bisected. An end that is
    reached cleanly is the range's end.
    """
    ck = checker or FaceChecker(deformer)
    out: dict[int, tuple[int, int]] = {}
    for f in FAPS[2:]:
        if f.number in deformer.supported_faps:
            lo, hi = f.accepted_range
            out[f.number] = (_clean_up_to(deformer, ck, f.number, lo, steps),
                             _clean_up_to(deformer, ck, f.number, hi, steps))  # fmt: skip
    return out


def _clean_up_to(deformer, ck: FaceChecker, number: int, end: int, steps: int) -> int:
    """How far from 0 towards ``end`` FAP ``number`` goes before its first defect (``end`` if it never has one)."""
    if end == 0:
        return 0
    vec = np.zeros(68)
    vec[number - 1] = end
    subset = ck.triangles_moved_by(deformer.deform(vec))  # only triangles this FAP moves can fold

    def bad(v: float) -> bool:
        vec[number - 1] = v
        return not ck.defects(deformer.deform(vec), subset).fold_free

    good, hit = 0.0, None
    for k in range(1, steps + 1):
        v = end * k / steps
        if bad(v):
            hit = v
            break
        good = v
    if hit is not None:
        for _ in range(BISECT_STEPS):
            mid = (good + hit) / 2
            good, hit = (good, mid) if bad(mid) else (mid, hit)
    return int(np.trunc(good))


def library_use(library=None) -> dict[int, tuple[float, float]]:
    """{FAP number: (lowest, highest)} value any library viseme or expression gives it at full intensity."""
    from muscles.resolve import default_library  # noqa: PLC0415

    lib = library or default_library()
    rows = [lib.viseme(v.number) for v in VISEMES[1:]] + [lib.expression(e.number) for e in EXPRESSIONS[1:]]
    arr = np.array(rows)
    return {n + 1: (float(arr[:, n].min()), float(arr[:, n].max())) for n in range(2, 68) if arr[:, n].any()}


def check_face(deformer, sweep: bool = True) -> dict:
    """Everything `fba face check` reports, as plain data."""
    ck = FaceChecker(deformer)
    poses = {}
    for name, vec in named_poses(deformer.rig, deformer.points0).items():
        poses[name] = ck.defects(deformer.deform(vec), unturned=deformer.deform(vec, head=False)).to_dict()
    rep: dict = {"face": deformer.face.name, "vertices": deformer.n, "skin_triangles": len(ck.tris),
                 "lid_margin_mm": ck.margin, "limits": list(ck.limits), "poses": poses}  # fmt: skip
    if sweep:
        ranges = fold_free_ranges(deformer, ck)
        use = library_use()
        faps = {}
        for n, (lo, hi) in ranges.items():
            f = fap(n)
            u = use.get(n)
            entry = {"fold_free": [lo, hi], "standard": [f.min_value, f.max_value]}
            if u is not None:
                entry["library"] = [u[0], u[1]]
                entry["library_inside"] = bool(lo <= u[0] and u[1] <= hi)
            faps[f.name] = entry
        rep["faps"] = faps
        rep["unsupported_faps"] = {fap(n).name: why for n, why in sorted(deformer.unsupported_faps.items())}
    rep["ok"] = all(p["ok"] for p in poses.values()) and all(
        e.get("library_inside", True) for e in rep.get("faps", {}).values()
    )
    return rep


def format_report(rep: dict) -> str:
    """The text `fba face check` prints."""
    out = [f"face: {rep['face']} ({rep['vertices']} vertices, {rep['skin_triangles']} skin triangles; "
           f"lid margin {rep['lid_margin_mm']} mm)"]  # fmt: skip
    for lim in rep["limits"]:
        out.append(f"  not checked: {lim}")
    out.append(f"{'pose':24s} {'flipped':>8s} {'(lips)':>7s} {'lid vtx':>8s} {'lid mm':>7s} {'lips mm':>8s}")
    for name, p in rep["poses"].items():
        out.append(f"{name:24s} {p['flipped_triangles']:8d} {p['flipped_lip_triangles']:7d} "
                   f"{p['lid_vertices_in_eyeball']:8d} {p['lid_depth_mm']:7.2f} {p['lip_overlap_mm']:8.2f}"
                   f"{'' if p['ok'] else '   FAIL'}")  # fmt: skip
    if "faps" in rep:
        out.append(f"{'FAP':24s} {'fold-free':>14s} {'standard':>14s} {'library':>14s}")
        for name, e in rep["faps"].items():
            lib = e.get("library")
            lib_s = f"{lib[0]:g}..{lib[1]:g}" if lib else "-"
            flag = "" if e.get("library_inside", True) else "   LIBRARY OUTSIDE"
            out.append(f"{name:24s} {e['fold_free'][0]:>6d}..{e['fold_free'][1]:<6d} "
                       f"{e['standard'][0]:>6d}..{e['standard'][1]:<6d} {lib_s:>14s}{flag}")  # fmt: skip
        if rep.get("unsupported_faps"):
            out.append("not swept (unsupported on this face): " + ", ".join(rep["unsupported_faps"]))
    out.append("ok" if rep["ok"] else "DEFECTS FOUND")
    return "\n".join(out)
