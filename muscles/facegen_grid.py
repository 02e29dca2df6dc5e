"""The head skin as a latitude/longitude grid cast onto the implicit surface, with slits for mouth and eyes.

Why a grid: rows and columns make the lip contact line and the eyelid margins exact rows of vertices, so the
mouth can be split into two rims (duplicated vertices, no shared edge) and the eye slits opened into an
almond by moving rows in parameter space, before the rays are cast. Densities put small cells on the face and
large ones on the back of the head.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from muscles.facegen_sdf import head_sdf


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


def cast(origin: np.ndarray, dirs: np.ndarray, sdf=head_sdf, t_max: float = 280.0, step: float = 1.0) -> np.ndarray:
    """First exit of each ray from the solid (sdf < 0 inside), by marching then bisection."""
    dirs = dirs.reshape(-1, 3)
    out = np.empty_like(dirs)
    ts = np.arange(0.0, t_max + step, step)
    for s in range(0, len(dirs), 2048):
        d = dirs[s : s + 2048]
        pts = origin + ts[None, :, None] * d[:, None, :]
        f = sdf(pts.reshape(-1, 3)).reshape(len(d), len(ts))
        outside = f > 0
        first = np.argmax(outside, axis=1)
        first[~outside.any(axis=1)] = len(ts) - 1
        lo, hi = ts[np.maximum(first - 1, 0)], ts[first]
        for _ in range(24):
            mid = 0.5 * (lo + hi)
            fm = sdf(origin + mid[:, None] * d)
            inside = fm < 0
            lo = np.where(inside, mid, lo)
            hi = np.where(inside, hi, mid)
        out[s : s + 2048] = origin + (0.5 * (lo + hi))[:, None] * d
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
    d_az = lambda a: 0.30 + 0.75 * _bump(a, -1.0, 1.0, 0.08) + 0.55 * _bump(a, -0.5, 0.5, 0.06)  # noqa: E731
    half = sample_by_density(0.0, np.pi, n_half + 1, lambda a: d_az(a))
    az = np.concatenate([-half[1:-1][::-1], half])
    d_el = lambda e: (  # noqa: E731
        0.30 + 0.70 * _bump(e, -1.12, 0.60, 0.06) + 0.45 * np.exp(-(((e + 0.69) / 0.13) ** 2))
        + 0.30 * np.exp(-(((e - 0.12) / 0.12) ** 2))
    )
    el = sample_by_density(-np.pi / 2, np.pi / 2, n_rows + 2, d_el)[1:-1]
    return az, el


def nearest_index(values: np.ndarray, x: float) -> int:
    return int(np.argmin(np.abs(values - x)))
