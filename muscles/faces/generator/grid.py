"""The head skin as a latitude/longitude grid cast onto the implicit surface, with slits for mouth and eyes.

Why a grid: rows and columns make the lip contact line and the eyelid margins exact rows of vertices, so the
mouth can be split into two rims (duplicated vertices, no shared edge) and the eye slits opened into an
almond by moving rows in parameter space, before the rays are cast. Densities put small cells on the face and
large ones on the back of the head.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from muscles.faces.generator.layout import L
from muscles.faces.generator.sdf import head_sdf


def sample_by_density(lo: float, hi: float, n: int, density) -> np.ndarray:
    """n values from lo to hi (both included) spaced inversely to density(x): fixed, deterministic."""
    x = np.linspace(lo, hi, 4001)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (density(x[1:]) + density(x[:-1])) * np.diff(x))])
    return np.interp(np.linspace(0.0, cdf[-1], n), cdf, x)


def _bump(x: np.ndarray, lo: float, hi: float, soft: float) -> np.ndarray:
    return 1.0 / (1.0 + np.exp(-(x - lo) / soft)) * (1.0 / (1.0 + np.exp((x - hi) / soft)))


def directions(az: np.ndarray, el: np.ndarray) -> np.ndarray:
    """Unit vectors: azimuth 0 = +z (front), +pi/2 = +x (face's left); elevation +pi/2 = +y."""
    ce = np.cos(el)
    return np.stack([ce * np.sin(az), np.sin(el), ce * np.cos(az)], axis=-1)


def ray_origin(el: np.ndarray) -> np.ndarray:
    """Where the ray of elevation `el` starts: behind the eyes for the top of the head, further forward for
    the nose (so its sides are not hidden), lower for the lower face (so rays meet the lips, the labiomental
    fold and the under-chin less obliquely). The origin only moves forward while the rays point upwards, and
    only down as they turn down, so neighbouring rays never cross in front of it."""
    el = np.asarray(el, dtype=float)[..., None]
    o0, o1, o2 = np.array(L.origin), np.array(L.origin_mid), np.array(L.origin_low)
    s1 = np.clip((0.5 - el) / 0.45, 0.0, 1.0)  # moving forward and down while the rays point upwards
    s2 = np.clip((0.05 - el) / 0.65, 0.0, 1.0)  # then back and down
    s1, s2 = s1 * s1 * (3 - 2 * s1), s2 * s2 * (3 - 2 * s2)
    return o0 + s1 * (o1 - o0) + s2 * (o2 - o1)


def angles_of(p) -> tuple[float, float]:
    """Grid parameters (azimuth, elevation) of the ray that passes through point p."""
    p = np.asarray(p, dtype=float)

    def gap(e: float) -> float:  # decreasing in e: a lower origin sees p higher
        d = p - ray_origin(np.array(e))
        return float(np.arctan2(d[1], np.hypot(d[0], d[2]))) - e

    lo, hi = -np.pi / 2, np.pi / 2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) > 0 else (lo, mid)
    e = 0.5 * (lo + hi)
    d = p - ray_origin(np.array(e))
    return float(np.arctan2(d[0], d[2])), e


def cast_angles(az: np.ndarray, el: np.ndarray) -> np.ndarray:
    """Skin points of the rays with grid parameters (az, el)."""
    az, el = np.asarray(az, float).ravel(), np.asarray(el, float).ravel()
    return cast(ray_origin(el), directions(az, el))


def cast(origin: np.ndarray, dirs: np.ndarray, sdf=head_sdf, t_max: float = 280.0, step: float = 1.0) -> np.ndarray:
    """Last exit of each ray from the solid (sdf < 0 inside), by marching then bisection.

    The last exit, not the first: blended primitives can leave thin gaps inside the head, and the skin is the
    outermost crossing."""
    dirs = dirs.reshape(-1, 3)
    origin = np.broadcast_to(np.asarray(origin, dtype=float), dirs.shape)
    out = np.empty_like(dirs)
    ts = np.arange(0.0, t_max + step, step)
    for s in range(0, len(dirs), 2048):
        d = dirs[s : s + 2048]
        o = origin[s : s + 2048]
        pts = o[:, None, :] + ts[None, :, None] * d[:, None, :]
        f = sdf(pts.reshape(-1, 3)).reshape(len(d), len(ts))
        inside = f <= 0
        # last sample inside; the crossing lies between it and the next one
        last_in = len(ts) - 1 - np.argmax(inside[:, ::-1], axis=1)
        first = np.minimum(last_in + 1, len(ts) - 1)
        lo, hi = ts[np.maximum(first - 1, 0)], ts[first]
        for _ in range(24):
            mid = 0.5 * (lo + hi)
            fm = sdf(o + mid[:, None] * d)
            inside = fm < 0
            lo = np.where(inside, mid, lo)
            hi = np.where(inside, hi, mid)
        out[s : s + 2048] = o + (0.5 * (lo + hi))[:, None] * d
    return out


@dataclass
class Slit:
    """A cut along grid row `row` between columns c0 < c1 (the end columns stay joined)."""

    name: str
    row: int
    c0: int
    c1: int
    dup: dict[int, int] = field(default_factory=dict)  # column -> index of the lower rim's copy

    @property
    def inner_cols(self) -> range:
        return range(self.c0 + 1, self.c1)


@dataclass
class Grid:
    az: np.ndarray  # (C,) column azimuths, symmetric about 0
    el: np.ndarray  # (R,) row elevations, poles excluded
    slits: list[Slit]

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.el), len(self.az)

    def vid(self, r: int, c: int) -> int:
        return r * len(self.az) + (c % len(self.az))


def make_angles(n_half: int, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Column azimuths (symmetric, with 0 and pi) and row elevations, dense on the face."""
    d_az = lambda a: (  # noqa: E731
        0.30 + 0.75 * _bump(a, -1.0, 1.0, 0.08) + 0.45 * _bump(a, -0.5, 0.5, 0.06) + 0.45 * _bump(a, -0.3, 0.3, 0.04)
    )
    half = sample_by_density(0.0, np.pi, n_half + 1, lambda a: d_az(a))
    az = np.concatenate([-half[1:-1][::-1], half])
    e_chin = angles_of((0.0, -125.0, 70.0))[1]
    e_brow = angles_of((0.0, 45.0, 90.0))[1]
    e_mouth = angles_of((0.0, L.stomion_y, 95.0))[1]
    e_eye = angles_of((L.eye_c[0], L.eye_c[1], 88.0))[1]
    d_el = lambda e: (  # noqa: E731
        0.30 + 0.70 * _bump(e, e_chin, e_brow, 0.06) + 0.75 * np.exp(-(((e - e_mouth) / 0.12) ** 2))
        + 0.30 * np.exp(-(((e - e_eye) / 0.12) ** 2)) + 0.25 * _bump(e, -1.45, e_chin, 0.06)
    )
    el = sample_by_density(-np.pi / 2, np.pi / 2, n_rows + 2, d_el)[1:-1]
    return az, el


def taubin(points: np.ndarray, tris: np.ndarray, pinned: np.ndarray, iterations: int = 10,
           lam: float = 0.5, mu: float = -0.53) -> np.ndarray:  # fmt: skip
    """Taubin smoothing (a shrink step, then an inflate step; no net shrinkage) with pinned vertices fixed.

    It evens out the terraces that rays grazing steep walls (the sides of the nose, the lip folds) leave."""
    import scipy.sparse as sp  # noqa: PLC0415

    n = len(points)
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    e = np.concatenate([e, e[:, ::-1]])
    A = sp.csr_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    A.data[:] = 1.0
    deg = np.asarray(A.sum(axis=1)).ravel()
    W = sp.diags(1.0 / np.maximum(deg, 1)) @ A
    free = np.ones(n, bool)
    free[pinned] = False
    free &= deg > 0
    p = points.copy()
    for _ in range(iterations):
        for f in (lam, mu):
            delta = W @ p - p
            p[free] += f * delta[free]
    return p


def nearest_index(values: np.ndarray, x: float) -> int:
    return int(np.argmin(np.abs(values - x)))
