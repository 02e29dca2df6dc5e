"""The source paper's displacement-controlling muscle model, as pure functions on arrays.

Yu Lu (2001), as summarised in ../shared/design/ARCHITECTURE.md:

* parallel muscle: ``D = Δ·cos(d/R·π/2)`` for ``d < R``, 0 beyond (d = distance from the control point);
* orbicular muscle: with ``dn = x²/a² + y²/b²`` in the control ellipse's frame,
  ``D = Δ·sin(dn·π/2)`` inside (``dn <= 1``), ``D = Δ·cos((dn−1)/(R−1)·π/2)`` for ``1 < dn <= R``, 0 beyond;
  the formulas hold in the first quadrant, the other quadrants take the signs their position implies.

One departure, for the mouth only (`radius_falloff`): outside its ellipse the cos runs over the normalised
radius √dn instead of dn, since over dn the profile drops fastest at its very end (see docs/muscles.md).

Nothing here knows about faces or FAPs: the rig and the deformer (and the 2-D photo renderer) build on these.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numba import njit
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

HALF_PI = np.pi / 2.0


def kernel(fn=None, **options):
    """numba's ``njit`` with its on-disk cache (compiled once, loaded at later starts), or without where no cache
    folder is writable (a read-only install and no writable home: numba then refuses ``cache=True`` outright),
    compiled at each start instead. ``options`` go to ``njit`` (``inline="always"`` for a kernel's helpers)."""

    def wrap(f):
        try:
            return njit(cache=True, **options)(f)
        except RuntimeError:  # "cannot cache function ...: no locator available"
            return njit(**options)(f)

    return wrap(fn) if fn is not None else wrap


def parallel_falloff(d: "np.ndarray | float", R: float) -> np.ndarray:
    """Weight of a parallel muscle at distance ``d`` from its control point: cos(d/R·π/2) inside R, else 0."""
    if not R > 0:
        raise ValueError(f"parallel muscle radius must be > 0, got {R}")
    d = np.abs(np.asarray(d, dtype=np.float64))
    return np.where(d < R, np.cos(np.minimum(d / R, 1.0) * HALF_PI), 0.0)


def orbicular_falloff(dn: "np.ndarray | float", R: float) -> np.ndarray:
    """Weight of an orbicular muscle at normalised ellipse distance ``dn = x²/a² + y²/b²``.

    sin(dn·π/2) inside the ellipse (0 at its centre, 1 on it), cos((dn−1)/(R−1)·π/2) out to dn = R, 0 beyond.
    Both pieces are 1 at dn = 1, so the weight is continuous across the control ellipse.
    """
    if not R > 1:
        raise ValueError(f"orbicular muscle outer ratio R must be > 1, got {R}")
    dn = np.asarray(dn, dtype=np.float64)
    if np.any(dn < 0):
        raise ValueError("normalised ellipse distance dn must be >= 0")
    inside = np.sin(np.minimum(dn, 1.0) * HALF_PI)
    t = np.clip((dn - 1.0) / (R - 1.0), 0.0, 1.0)
    outside = np.where(dn <= R, np.cos(t * HALF_PI), 0.0)
    return np.where(dn <= 1.0, inside, outside)


def radius_falloff(dn: "np.ndarray | float", R: float) -> np.ndarray:
    """The mouth's outer falloff: cos((√dn − 1)/(√R − 1)·π/2) for 1 < dn ≤ R (1 inside, 0 beyond R).

    Why not the paper's cos((dn−1)/(R−1)·π/2): dn grows with the square of the distance, so that profile
    drops fastest at its very end (π/2·2√R/(R−1) per unit of normalised radius, 1.8 at R = 4.8, against
    π/2/(√R−1) = 1.3 here), where the mesh is coarsest; a raised mouth corner there lifted one row of the
    cheek past the next (the built-in head folded at raise_cornerlip 247, the library's joy sends 260).
    Same reach (0 from dn = R), same 1 on the ellipse, slope 0 there as the paper's.
    """
    if not R > 1:
        raise ValueError(f"orbicular muscle outer ratio R must be > 1, got {R}")
    dn = np.asarray(dn, dtype=np.float64)
    if np.any(dn < 0):
        raise ValueError("normalised ellipse distance dn must be >= 0")
    t = np.clip((np.sqrt(dn) - 1.0) / (math.sqrt(R) - 1.0), 0.0, 1.0)
    return np.where(dn <= R, np.cos(t * HALF_PI), 0.0)


def ring_corners(m, feature_points: "dict[str, int]", points: np.ndarray) -> "dict[str, int]":
    """A lip ring's corners as {point: vertex}: the control points at its outer contour's ends (within 5% of
    the farthest along the ellipse's a-axis); none for a ring without an inner contour. What `corner_reach`
    spreads round (the deformer) and the muscle overlay draws."""
    if not m.inner:
        return {}
    fids = {c.point: feature_points[c.point] for c in m.controls}
    x = np.abs((to_frame(points[list(fids.values())], m.centre, m.frame)[:, :2] @ rotation_2d(m.angle))[:, 0])
    return {q: i for (q, i), xi in zip(fids.items(), x) if xi >= 0.95 * x.max()}


def corner_reach_towards(offsets: np.ndarray, side: float, reach: float, reach_out: float) -> np.ndarray:
    """How far (mm) a mouth corner's reach goes in the direction of each of ``offsets`` (N, 3) from it: ``reach``
    up, down and towards the midline, ``reach_out`` straight out (x away from the midline, whose side of the
    corner ``side`` is the sign of), blended in between by k, the direction's cosine with the outward x axis
    seen from the front (in the xy plane: the cheek beside the corner lies behind it; 0 pointing inwards), as
    1/r = (1 − k)/reach + k/reach_out."""
    o = np.asarray(offsets, dtype=np.float64)
    k = np.clip(side * o[:, 0] / np.maximum(np.hypot(o[:, 0], o[:, 1]), 1e-12), 0.0, 1.0)
    return 1.0 / ((1.0 - k) / reach + k / reach_out)


def corner_side(points: np.ndarray, corners: "dict[str, int]", q: str) -> float:
    """Which way (±1 in x) is out, away from the midline, at corner ``q``: away from the corners' middle."""
    xs = [float(points[i, 0]) for i in corners.values()]
    off = float(points[corners[q], 0]) - (float(np.mean(xs)) if len(xs) > 1 else 0.0)
    return 1.0 if off >= 0 else -1.0


def corner_reach(points: np.ndarray, corners: "dict[str, int]", reach: float, reach_out: float, steps=(),
                 width: float = 0.0):  # fmt: skip
    """Per corner (its vertex in ``corners``), the paper's cos round it at each of ``points`` over the reach in
    that direction (`corner_reach_towards`), eased across the edges of the ``steps``, (group mask, factor) of the
    muscle's attenuations (`eased_step`)."""
    ease = np.prod([eased_step(points, g, a, width) for g, a in steps], axis=0) if corners and steps else 1.0
    out = {}
    for q, i in corners.items():
        o = points - points[i]
        r = corner_reach_towards(o, corner_side(points, corners, q), reach, reach_out)
        out[q] = parallel_falloff(np.linalg.norm(o, axis=1) / r, 1.0) * ease
    return out


def eased_step(points: np.ndarray, inside: np.ndarray, factor: float, width: float) -> np.ndarray:
    """What turns weights that a group's attenuation scaled (× ``factor`` on the group ``inside``, a step at its
    edge) into weights that ease from 1 to ``factor`` across the edge: sin² over ``width`` mm centred on it."""
    if not inside.any() or inside.all() or width <= 0:
        return np.ones(len(points))
    ease = ease_across(signed_edge_distance(points, inside, width), factor, width)
    return ease / np.where(inside, max(factor, 1e-12), 1.0)  # a group attenuated to 0 stays 0 (its weights are)


def signed_edge_distance(points: np.ndarray, inside: np.ndarray, cap: float) -> np.ndarray:
    """(N,) each vertex's distance to the edge of the group ``inside``, negative inside it, clipped to ±``cap``."""
    out = np.where(inside, -cap, cap)
    if not inside.any() or inside.all():  # a group the face lacks (a rig's rule may name one), or everything
        return out
    lo, hi = points[inside].min(axis=0) - cap, points[inside].max(axis=0) + cap
    near = ~inside & np.all((points >= lo) & (points <= hi), axis=1)  # only these can lie within cap of the group
    out[near] = cKDTree(points[inside]).query(points[near], distance_upper_bound=cap)[0]
    out[inside] = -cKDTree(points[near]).query(points[inside], distance_upper_bound=cap)[0] if near.any() else -cap
    return np.clip(out, -cap, cap)


def eased_attenuation(signed: np.ndarray, group_points: np.ndarray, factor: float, width: float,
                      anchor: np.ndarray) -> np.ndarray:  # fmt: skip
    """(N,) a group's attenuation ``factor`` eased in across its edge (`ease_across` over ``width`` mm), narrower
    where the muscle's control point ``anchor`` lies nearer the group, so that the point keeps its weight (the
    key invariant). A step at the edge creased the ICT head under its lower lip, where the chin's muscle (lower
    lip × 0.5) moved the skin 4.3 mm on one side and 1.5 on the other, 2.3 mm apart: 59° at depress_chin 341."""
    inside = signed < 0
    if not len(group_points) or inside.all():
        return np.where(inside, factor, 1.0)
    width = min(width, 1.8 * float(np.linalg.norm(group_points - anchor, axis=1).min()))
    return ease_across(signed, factor, width) if width > 0 else np.where(inside, factor, 1.0)


def ease_across(signed: np.ndarray, factor: float, width: float) -> np.ndarray:
    """A factor eased from 1 outside to ``factor`` inside a group by sin² over ``width`` mm centred on its edge
    (``signed``: `signed_edge_distance`, clipped to at least width/2)."""
    return factor + (1.0 - factor) * np.sin(np.clip((signed + width / 2) / width, 0.0, 1.0) * HALF_PI) ** 2


def midline_share(x: np.ndarray, mid: float, side_x: float, width: float) -> np.ndarray:
    """A muscle's share of the midline ``mid`` with its mirror twin: 1 on its own side (that of ``side_x``) beyond
    ``width`` mm from the midline, 0 beyond it on the other side, cos² between (the twin gets the rest)."""
    t = np.clip(((x - mid) * np.sign(side_x - mid) + width) / (2 * width), 0.0, 1.0)
    return np.sin(t * np.pi / 2) ** 2


def ellipse_distance(x: np.ndarray, y: np.ndarray, a: float, b: float) -> np.ndarray:
    """The paper's normalised distance dn = x²/a² + y²/b² (1 on the ellipse)."""
    if not (a > 0 and b > 0):
        raise ValueError(f"ellipse axes must be > 0, got a={a}, b={b}")
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    return (x / a) ** 2 + (y / b) ** 2


def quadrant_signs(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signs (sx, sy) that carry the first-quadrant formulas to a point's own quadrant.

    An expansion Δx > 0 moves points on the +x side towards +x and points on the −x side towards −x; the
    axes themselves (x = 0 or y = 0) count as positive, so a point on an axis is never left without a sign.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    return np.where(x >= 0, 1.0, -1.0), np.where(y >= 0, 1.0, -1.0)


def orbicular_displacement(
    x: np.ndarray, y: np.ndarray, dx: float, dy: float, a: float, b: float, R: float
) -> np.ndarray:
    """The paper's 2-D orbicular displacement (N,2) for an expansion (Δx, Δy) of the ellipse (a, b).

    Positive Δ expands the ellipse (points move away from its centre), negative contracts it.
    """
    w = orbicular_falloff(ellipse_distance(x, y, a, b), R)
    sx, sy = quadrant_signs(x, y)
    return np.stack([sx * dx * w, sy * dy * w], axis=-1)


def axis_angle(R: np.ndarray) -> tuple[np.ndarray, float]:
    """A 3-D rotation's unit axis and angle, from its skew part (scipy's Rotation costs tens of µs, and a
    frame of the deformer has a millisecond)."""
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = math.hypot(*w)
    if s < 1e-6:  # almost no turn, or almost half a turn, where the skew part says little: scipy's way
        rv = Rotation.from_matrix(R).as_rotvec()
        a = float(np.linalg.norm(rv))
        return (rv / a if a > 0 else np.array([1.0, 0.0, 0.0])), a
    return w / s, math.atan2(s / 2, (R[0, 0] + R[1, 1] + R[2, 2] - 1) / 2)


def turn_rows(points: np.ndarray, rot: np.ndarray, about: np.ndarray, fade: "tuple | None" = None) -> None:
    """``points`` (n, 3) turned in place by ``rot`` about the point ``about``; ``fade`` = (ids, shares, axis,
    angle): the rows ``ids`` (sorted) turn by only their share of the turn (``rot`` is ``angle`` about ``axis``:
    the neck under a turning head). Compiled (`_turn`): on 27k rows numpy's product, its broadcast shift and the
    neck's own turn cost 0.3-0.4 ms, the loop a tenth of that."""
    ids, share, axis, angle = fade if fade is not None else (_NO_IDS, _NO_SHARES, np.zeros(3), 0.0)
    x = min(abs(float(angle)), math.pi) / 2
    terms = next((n for n, r in enumerate(_REACH, 1) if x <= r), len(_SIN_COS))
    work = points if points.flags.c_contiguous and points.dtype == np.float64 else np.ascontiguousarray(points, float)
    _turn(work, np.ascontiguousarray(rot, float), np.asarray(about, float), ids, share, np.asarray(axis, float),
          float(angle), terms)  # fmt: skip
    if work is not points:
        points[...] = work


_NO_IDS, _NO_SHARES = np.zeros(0, dtype=np.int64), np.zeros(0)
#: `sin_versine`'s Taylor coefficients (sin h / h, cos h: by powers of h²) and the largest h each count of terms
#: serves to 1e-17.
_SIN_COS = np.array([[(-1) ** k / math.factorial(2 * k + 1), (-1) ** k / math.factorial(2 * k)] for k in range(12)])
_REACH = [(math.factorial(2 * n) * 1e-17) ** (1 / (2 * n)) for n in range(1, 12)]


@kernel(inline="always")
def sin_versine(t: float, terms: int) -> tuple:
    """sin t and 1 − cos t by the Taylor series of the half angle h (sin t = 2·sin h·cos h, 1 − cos t = 2·sin² h)
    to ``terms`` terms (`_REACH`: enough for 1e-17 up to a bound on |t|). Why: a multiply-add is ~1 ns, libm's
    sin or cos ~10-20; the neck takes both for each of its vertices each frame the head turns."""
    h = 0.5 * t
    h2 = h * h
    s, c = _SIN_COS[terms - 1, 0], _SIN_COS[terms - 1, 1]
    for j in range(terms - 2, -1, -1):
        s = s * h2 + _SIN_COS[j, 0]
        c = c * h2 + _SIN_COS[j, 1]
    s *= h
    return 2.0 * s * c, 2.0 * s * s


@kernel
def _turn(p, R, c, ids, share, k, angle, terms) -> None:
    """`turn_rows`' loop: each row is R·(p − c) + c, a faded row v + sin t·(k × v) + (1 − cos t)·(k × (k × v))
    with v = p − c and t its share of the angle (Rodrigues' formula)."""
    r = 0
    for i in range(len(p)):
        x, y, z = p[i, 0] - c[0], p[i, 1] - c[1], p[i, 2] - c[2]
        if r < len(ids) and ids[r] == i:
            s, v = sin_versine(share[r] * angle, terms)
            r += 1
            ax, ay, az = k[1] * z - k[2] * y, k[2] * x - k[0] * z, k[0] * y - k[1] * x  # k × v
            bx, by, bz = k[1] * az - k[2] * ay, k[2] * ax - k[0] * az, k[0] * ay - k[1] * ax  # k × (k × v)
            p[i, 0] = x + s * ax + v * bx + c[0]
            p[i, 1] = y + s * ay + v * by + c[1]
            p[i, 2] = z + s * az + v * bz + c[2]
        else:
            p[i, 0] = R[0, 0] * x + R[0, 1] * y + R[0, 2] * z + c[0]
            p[i, 1] = R[1, 0] * x + R[1, 1] * y + R[1, 2] * z + c[1]
            p[i, 2] = R[2, 0] * x + R[2, 1] * y + R[2, 2] * z + c[2]


def eye_rotation(yaw: float, pitch: float) -> np.ndarray:
    """Eyeball rotation: positive yaw turns the gaze to the face's left (+x), positive pitch turns it down.
    Spelt out (R_y(yaw) · R_x(pitch)) with floats: two per frame, in a millisecond's budget."""
    c_y, s_y, c_p, s_p = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    return np.array([[c_y, s_y * s_p, s_y * c_p], [0.0, c_p, -s_p], [-s_y, c_y * s_p, c_y * c_p]])


def head_rotation(pitch: float, yaw: float, roll: float) -> np.ndarray:
    """Head rotation (yaw · pitch · roll): pitch down, yaw to the face's left, roll towards its right shoulder.

    The sign conventions follow the FAP table's "+dir" column (codec/faps.py); the order of composition is
    this project's choice (UNVERIFIED against the standard, which the public sources do not settle). Spelt out
    with floats, as `eye_rotation` (three 3×3 products cost more than the rest of the turn's set-up).
    """
    c_y, s_y, c_p, s_p = math.cos(yaw), math.sin(yaw), math.cos(pitch), math.sin(pitch)
    c_r, s_r = math.cos(roll), math.sin(roll)
    a, b = s_y * s_p, c_y * s_p
    return np.array([[c_y * c_r + a * s_r, a * c_r - c_y * s_r, s_y * c_p], [c_p * s_r, c_p * c_r, -s_p],
                     [b * s_r - s_y * c_r, s_y * s_r + b * c_r, c_y * c_p]])  # fmt: skip


def rotation_2d(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def fit_ellipse(points2d: np.ndarray, angle: float | None = None) -> tuple[np.ndarray, float, float, float]:
    """Fit an ellipse to >= 4 points in a plane; returns (centre (2,), a, b, angle).

    The orientation comes from the points' principal axis (or is given); in that rotated frame the
    axis-aligned conic A·u² + C·v² + D·u + E·v = 1 is solved by least squares, which is exact for four points
    such as the two eye corners and the two eyelid centres. ``a`` is the semi-axis along ``angle``.
    Raises ValueError when the points do not determine an ellipse.
    """
    p = np.asarray(points2d, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 4:
        raise ValueError(f"fit_ellipse needs at least 4 points in 2-D, got shape {p.shape}")
    mean = p.mean(axis=0)
    if angle is None:
        cov = np.cov((p - mean).T)
        evals, evecs = np.linalg.eigh(cov)
        major = evecs[:, int(np.argmax(evals))]
        angle = float(np.arctan2(major[1], major[0]))
        if angle > HALF_PI:  # keep the major axis pointing to +x-ish
            angle -= np.pi
        elif angle <= -HALF_PI:
            angle += np.pi
    rot = rotation_2d(angle)
    uv = (p - mean) @ rot  # coordinates in the ellipse's frame (columns of rot are its axes)
    scale = float(np.abs(uv).max()) or 1.0
    q = uv / scale
    design = np.column_stack([q[:, 0] ** 2, q[:, 1] ** 2, q[:, 0], q[:, 1]])
    coef, *_ = np.linalg.lstsq(design, np.ones(len(q)), rcond=None)
    A, C, D, E = coef
    if not (A > 0 and C > 0):
        raise ValueError("the points do not lie on an ellipse (degenerate or hyperbolic fit)")
    u0, v0 = -D / (2 * A), -E / (2 * C)
    rhs = 1 + A * u0**2 + C * v0**2
    a = float(np.sqrt(rhs / A) * scale)
    b = float(np.sqrt(rhs / C) * scale)
    centre = mean + rot @ (np.array([u0, v0]) * scale)
    return centre, a, b, float(angle)


def plane_frame(points3d: np.ndarray, normal_hint: "np.ndarray | None" = None) -> np.ndarray:
    """An orthonormal frame (3,3) whose rows are (u, v, n) for the best plane through the points.

    n points towards ``normal_hint`` (default +z, out of the face); u is the world +x axis projected
    into the plane, so a face's local frames keep "left" and "up" where a person expects them.
    """
    p = np.asarray(points3d, dtype=np.float64)
    hint = np.array([0.0, 0.0, 1.0]) if normal_hint is None else np.asarray(normal_hint, dtype=np.float64)
    if len(p) >= 3:
        _, s, vt = np.linalg.svd(p - p.mean(axis=0))
        n = vt[2] if s[1] > 1e-9 else hint
    else:
        n = hint
    if np.dot(n, hint) < 0:
        n = -n
    n = n / np.linalg.norm(n)
    u = np.array([1.0, 0.0, 0.0]) - n[0] * n
    if np.linalg.norm(u) < 1e-9:
        u = np.array([0.0, 1.0, 0.0]) - n[1] * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return np.vstack([u, v, n])


def to_frame(points3d: np.ndarray, centre: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """Coordinates (N,3) of points in a local frame: (u, v, depth along n) relative to ``centre``."""
    return (np.asarray(points3d, dtype=np.float64) - np.asarray(centre, dtype=np.float64)) @ np.asarray(frame).T


def ellipse_curve(
    centre: np.ndarray, a: float, b: float, angle: float, frame: np.ndarray, n: int = 64
) -> np.ndarray:
    """A closed 3-D polyline (n+1, 3) of the ellipse on the local plane ``frame`` (rows u, v, normal), for overlays.

    ``angle`` turns the ellipse's a-axis from u towards v; the last point repeats the first.
    """
    t = np.linspace(0.0, 2 * np.pi, n + 1)
    local = np.column_stack([a * np.cos(t), b * np.sin(t)]) @ rotation_2d(angle).T
    f = np.asarray(frame, dtype=np.float64)
    return np.asarray(centre, dtype=np.float64) + local[:, :1] * f[0] + local[:, 1:2] * f[1]


def polyline_distance(p: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Distance (N,) from points (N, D) to a polyline (K, D), in any dimension (the 3-D lips, a photo's plane)."""
    if len(line) == 1:
        return np.linalg.norm(p - line[0], axis=1)
    best = np.full(len(p), np.inf)
    for a, b in zip(line[:-1], line[1:]):
        ab = b - a
        t = np.clip(((p - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(p - (a + t[:, None] * ab), axis=1))
    return best


def between_contours(s: np.ndarray, lam: np.ndarray, knots_in: np.ndarray, knots_out: np.ndarray) -> np.ndarray:
    """Where a lip vertex lies along the outer contour, for the outer contour's hats: its own place ``s`` where
    it lies on that contour (``lam`` = 1), its place carried over from the inner contour knot to knot
    (``knots_in[k]`` ↔ ``knots_out[k]``, e.g. 2.4 ↔ 8.3) where it lies on the inner one (``lam`` = 0), blended
    between; the inner contour's hats keep ``s``.

    Why: taken at the vertex's own place, an outer corner 3 mm wider than the inner one (the ICT head's) gave
    a vertex 1 mm inside the inner corner 93% of a corner pair's motion and the corner itself 100%: its tiny
    triangles folded in CH, oh and ou. Carried over, corresponding FAPs with equal values move the lip evenly.
    """
    ki, ko = np.asarray(knots_in, dtype=np.float64), np.asarray(knots_out, dtype=np.float64)
    order = np.argsort(ki)
    ki, ko = ki[order], ko[order]
    if np.any(np.diff(ko) <= 0):  # the contours' points are not in the same order: no correspondence
        return s
    return (1.0 - lam) * np.interp(s, ki, ko) + lam * s


def sideways_share(s: np.ndarray, s_mid: float, s_corner: float) -> np.ndarray:
    """A mouth corner's sideways motion along its lip, at places ``s`` along the contour: the fraction of the
    way from the lip's middle (``s_mid``, 0) to the corner (``s_corner``, 1), held at 1 beyond the corner.

    Why not the hats (`hat_weights`) the corner's vertical FAP uses: no other lip FAP moves the lip sideways,
    so under the hats the lip from the lm point to the corner took all of a corner's stretch, squeezed (or
    pulled) over a third of the lip's length; drawn in (CH, ou) it creased beside each corner. A contracting
    ring moves each place in proportion to its distance from the middle, as the scanned smile's lip does
    (ICT-FaceKit mouthSmile_L: 8.5 goes out 0.66 of the corner's 7.1 mm, at 0.60 of its distance).
    """
    return np.clip((np.asarray(s, dtype=np.float64) - s_mid) / (s_corner - s_mid), 0.0, 1.0)


@dataclass(frozen=True)
class Family:
    """A family of parallel muscles (a brow's three): their points' mean and main axis, each muscle's place along
    it (its hat's knot, `hat_weights`), and the line through the points in that order, which the falloff runs
    from. The deformer, the scalp's slide and the editor's overlay read it."""

    mean: np.ndarray
    axis: np.ndarray
    knots: dict[str, float]
    line: np.ndarray

    @classmethod
    def of(cls, names: list[str], points: np.ndarray) -> "Family":
        mean = points.mean(axis=0)
        axis = np.linalg.svd(points - mean)[2][0]
        along = (points - mean) @ axis
        return cls(mean, axis, {n: float(t) for n, t in zip(names, along)}, points[np.argsort(along)])

    def ordered(self) -> list[str]:
        """The muscles' names in the line's order."""
        return sorted(self.knots, key=self.knots.get)

    def share(self, points: np.ndarray, name: str) -> np.ndarray:
        """Muscle ``name``'s hat weight (N,) at ``points``: 1 at its own point, 0 from its neighbours' on."""
        h = hat_weights((points - self.mean) @ self.axis, np.array(list(self.knots.values())))
        return h[list(self.knots).index(name)]


def hat_weights(s: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """Smooth partition of unity (len(knots), N) over a 1-D parameter ``s``: weight 1 at its own knot.

    Between neighbouring knots the weights are cos² and sin² of the fraction of the way, so they sum to 1
    everywhere and a knot's own weight falls to 0 at its neighbours; outside the knots the end knot holds.
    Used along a lip or an eyelid so that equal FAP values move the whole contour evenly.
    """
    s = np.asarray(s, dtype=np.float64)
    k = np.asarray(knots, dtype=np.float64)
    order = np.argsort(k)
    ks = k[order]
    out = np.zeros((len(k), s.size))
    sc = np.clip(s.ravel(), ks[0], ks[-1])
    if len(ks) == 1:
        out[:] = 1.0
        return out.reshape((len(k),) + s.shape)
    j = np.clip(np.searchsorted(ks, sc, side="right") - 1, 0, len(ks) - 2)
    t = (sc - ks[j]) / np.maximum(ks[j + 1] - ks[j], 1e-12)
    lo = np.cos(t * HALF_PI) ** 2
    cols = np.arange(sc.size)
    sorted_out = np.zeros_like(out)
    sorted_out[j, cols] = lo
    sorted_out[j + 1, cols] += 1.0 - lo
    out[order] = sorted_out
    return out.reshape((len(k),) + s.shape)


def cotan_laplacian(points: np.ndarray, tris: np.ndarray) -> sp.csr_matrix:
    """The mesh's cotangent Laplacian (N×N, positive semi-definite). Why cotangents, not 1/length edge weights:
    harmonic fields under it reproduce a linear field on any triangulation, so a blend does not wobble where the
    triangles are irregular (1/length weights left 0.81 beside 0.85 at the ICT head's corners: a fold)."""
    t = np.asarray(tris)
    rows, cols, vals = [], [], []
    for k in range(3):
        i, j, o = t[:, (k + 1) % 3], t[:, (k + 2) % 3], t[:, k]
        u, v = points[i] - points[o], points[j] - points[o]
        cot = np.einsum("ij,ij->i", u, v) / np.maximum(np.linalg.norm(np.cross(u, v), axis=1), 1e-12)
        rows += [i, j]
        cols += [j, i]
        vals += [0.5 * cot, 0.5 * cot]
    n = len(points)
    w = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    return (sp.diags(np.asarray(w.sum(axis=1)).ravel()) - w).tocsr()


def two_knots(m: sp.spmatrix) -> tuple:
    """An np.interp as a map (`interp_matrix`) whose rows read two values each, as (j0, j1, w0, w1): ``m @ v`` is
    v[j0]·w0 + v[j1]·w1."""
    m = sp.csr_matrix(m)
    count = np.diff(m.indptr)
    if count.max(initial=0) > 2:
        raise ValueError("an interpolation reads two knots per value")
    j, w = np.zeros((m.shape[0], 2), dtype=np.int64), np.zeros((m.shape[0], 2))
    rows = np.repeat(np.arange(m.shape[0]), count)
    slot = np.arange(m.nnz) - np.repeat(m.indptr[:-1], count)
    j[rows, slot], w[rows, slot] = m.indices, m.data
    return j[:, 0].copy(), j[:, 1].copy(), w[:, 0].copy(), w[:, 1].copy()


def interp_matrix(x: np.ndarray, xp: np.ndarray) -> "sp.csr_matrix | None":
    """(len(x) × len(xp)) sparse: its product with ``fp`` is ``np.interp(x, xp, fp)``, to rounding, whatever
    ``xp`` (np.interp is linear in ``fp``: its columns are np.interp of the unit vectors; the lip rims' knots
    need not increase: where the lower rim runs past the corners they fold back). None where it is not
    linear (a NaN from repeated knots)."""
    m = np.column_stack([np.interp(x, xp, e) for e in np.eye(len(xp))]) if len(xp) else np.zeros((len(x), 0))
    rng = np.random.default_rng(0)
    fp = rng.normal(size=(2, len(xp)))
    if not np.isfinite(m).all() or any(np.abs(m @ f - np.interp(x, xp, f)).max(initial=0.0) > 1e-9 for f in fp):
        return None
    return sp.csr_matrix(m)


#: Where along the mouth (a fraction of the corner's distance from the midline) a lip push's share of its own
#: lip begins to go over to half and half: the lips move apart in the middle and together at the corners.
PUSH_SHARED_FROM = 0.5


def lip_push_share(x: np.ndarray, own: np.ndarray, left: float, right: float) -> np.ndarray:
    """A lip push's share at ``x`` (mm from the midline, +x towards the ``left`` corner's side): 1 on its own
    lip's side (``own``) and 0 on the other in the middle of the mouth, both going to 1/2 by cos² from
    `PUSH_SHARED_FROM` × the corner's distance to the corner; 1/2 beyond it.

    Why: push_t_lip and push_b_lip are sent apart (a pucker pushes the upper lip farther), yet the lips meet
    at the corners and the cheek beyond them is one sheet: each push must move all of that alike, or the
    corners tear or fold where two different pushes meet.
    """
    corner = np.where(x >= 0, left, right)
    t = np.clip((np.abs(x) / np.maximum(corner, 1e-9) - PUSH_SHARED_FROM) / (1.0 - PUSH_SHARED_FROM), 0.0, 1.0)
    apart = np.cos(t * np.pi / 2) ** 2  # 1: each lip its own push, 0: half and half
    return 0.5 + (np.where(own, 1.0, 0.0) - 0.5) * apart
