"""Even spacing of the skin grid below the chin: the rows and columns of the under-chin, throat and neck.

Why: the ray fan that casts the grid starts 18 mm behind the throat, so its columns crowd the throat's
midline (0.4 mm apart) while its rows fall 10–26 mm apart there. Such slivers shade as a seam down the
throat and flip when the head turns. Below the chin, each grid column is re-spaced along its own length
(a row on the edge of the neck's flat bottom), and each ring of the grid along its own length by a gentle
front-to-back density; the points are then put back on the implicit surface. The rows above stay as cast.
"""

from __future__ import annotations

import numpy as np

from muscles.faces.generator.layout import L
from muscles.faces.generator.sdf import head_sdf

RIM_ROW = 4  # the row on the bottom cut's edge (rows 0-3 on the cut)
RIM_HEIGHT = 4.0  # mm above the cut: the middle of its rounded edge
RING_FRONT = 0.8  # how much denser the columns are at the front of the neck than at its back


def _ramp(r: np.ndarray, full: float, none: float) -> np.ndarray:
    """1 up to row `full`, 0 from row `none` on, smooth in between."""
    s = np.clip((none - r) / (none - full), 0.0, 1.0)
    return s * s * (3 - 2 * s)


def _resample(line: np.ndarray, weight: np.ndarray, targets: np.ndarray, closed: bool = False) -> np.ndarray:
    """Points at the fractions `targets` (0..1) of a polyline's weighted length (weight per segment)."""
    pts = np.vstack([line, line[:1]]) if closed else line
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1) * weight
    s = np.concatenate([[0.0], np.cumsum(seg)])
    s /= s[-1]
    return np.stack([np.interp(targets, s, pts[:, k]) for k in range(3)], axis=1)


def project(points: np.ndarray, sdf=head_sdf, iterations: int = 6, h: float = 0.02) -> np.ndarray:
    """Newton steps onto the zero set along the (finite-difference) gradient."""
    p = points.copy()
    eye = np.eye(3) * h
    for _ in range(iterations):
        f = sdf(p)
        g = np.stack([(sdf(p + e) - sdf(p - e)) / (2 * h) for e in eye], axis=1)
        p -= (f / np.maximum(np.sum(g * g, axis=1), 1e-12))[:, None] * g
    return p


def even_lower_grid(points: np.ndarray, grid, bottom: int, r_top: int, r_full: int) -> np.ndarray:
    """The grid's rows 0..r_top-1 re-spaced: fully up to row r_full, blending into the cast rows at r_top."""
    R, C = grid.shape
    p = points.copy()
    rows = np.arange(r_top + 1)
    w_row = _ramp(rows.astype(float), r_full, r_top)
    # 1. along each column, from the bottom pole up to row r_top
    rim = L.neck_bottom + RIM_HEIGHT
    for c in range(C):
        ids = [grid.vid(r, c) for r in rows]
        line = np.vstack([p[bottom], p[ids]])
        weight = np.ones(len(line) - 1)
        seg = np.linalg.norm(np.diff(line, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        s /= s[-1]
        s_old = s[1:]
        # row RIM_ROW on the bottom cut's rounded edge, so the rows there run along it (across it they crumple)
        k = int(np.argmax(line[:, 1] > rim))
        f_rim = s[k - 1] + (s[k] - s[k - 1]) * (rim - line[k - 1, 1]) / (line[k, 1] - line[k - 1, 1])
        s_even = np.where(rows <= RIM_ROW, f_rim * (rows + 1) / (RIM_ROW + 1),
                          f_rim + (1 - f_rim) * (rows - RIM_ROW) / (r_top - RIM_ROW))  # fmt: skip
        target = w_row * s_even + (1 - w_row) * s_old
        p[ids[:-1]] = _resample(line, weight, target[:-1])
    p[: r_top * C] = project(p[: r_top * C])
    # 2. along each ring, towards a gentle front-to-back density of columns
    a = np.where(grid.az >= np.pi - 1e-9, grid.az - 2 * np.pi, grid.az)  # the back midline column first
    order = np.argsort(a)
    a = a[order]
    dens = 1.0 + RING_FRONT * np.exp(-((a / 0.9) ** 2))
    steps = np.diff(np.concatenate([a, [a[0] + 2 * np.pi]]))
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (dens + np.roll(dens, -1)) * steps)])
    u = cdf[:-1] / cdf[-1]  # target fractions round the ring, from the back midline
    for r in range(r_top):
        if w_row[r] <= 0:
            continue
        ids = np.array([grid.vid(r, c) for c in order])
        ring = p[ids]
        seg = np.linalg.norm(np.diff(np.vstack([ring, ring[:1]]), axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        s_old = s[:-1] / s[-1]
        target = w_row[r] * u + (1 - w_row[r]) * s_old  # both start at 0: the back midline column stays
        p[ids] = _resample(ring, np.ones(len(ring)), target, closed=True)
    p[: r_top * C] = project(p[: r_top * C])
    return p
