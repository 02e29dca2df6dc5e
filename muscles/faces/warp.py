"""A smooth 3-D warp through control points: thin-plate RBF on displacements plus an affine part.

Why displacements with a degree-1 polynomial: the warp then reproduces any affine map exactly (a uniform
scale of all targets scales the whole face, so its FAPU scale by the same factor), and targets equal to
the sources give a zero displacement field, so the warp is exactly the identity.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import RBFInterpolator

from codec.errors import FbaError


class CalibrationError(FbaError):
    """Feature points that cannot define a warp or a usable face (too few, coincident, contradictory)."""


class RbfWarp:
    """Maps points so that ``src[i]`` goes to ``dst[i]``; everything else follows smoothly."""

    def __init__(self, src: np.ndarray, dst: np.ndarray, names: list[str] | None = None) -> None:
        src = np.asarray(src, dtype=float).reshape(-1, 3)
        dst = np.asarray(dst, dtype=float).reshape(-1, 3)
        if src.shape != dst.shape:
            raise ValueError(f"src {src.shape} and dst {dst.shape} differ")
        names = names or [str(i) for i in range(len(src))]
        src, dst = _merge_coincident(src, dst, names)
        self.src, self.dst = src, dst
        disp = dst - src
        self._identity = not disp.any()
        self._interp = None
        if self._identity:
            return
        if len(src) < 4 or np.linalg.matrix_rank(np.c_[np.ones(len(src)), src - src.mean(0)], tol=1e-6) < 4:
            raise CalibrationError(
                f"a warp needs at least 4 feature points that are not all in one plane; got {len(src)} distinct points"
            )
        self._interp = RBFInterpolator(src, disp, kernel="thin_plate_spline", degree=1)

    @property
    def is_identity(self) -> bool:
        return self._identity

    def displacement(self, points: np.ndarray) -> np.ndarray:
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        if self._identity or len(pts) == 0:
            return np.zeros_like(pts)
        return self._interp(pts)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        return pts + self.displacement(pts)

    def jacobian(self, point: np.ndarray, h: float = 1e-3) -> np.ndarray:
        """3x3 derivative of the warp at a point (central differences): the local linear map."""
        p = np.asarray(point, dtype=float).reshape(3)
        steps = np.vstack([p + h * e for e in np.eye(3)] + [p - h * e for e in np.eye(3)])
        w = self(steps)
        return ((w[:3] - w[3:]) / (2 * h)).T


def _merge_coincident(src: np.ndarray, dst: np.ndarray, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Feature points that share a position (two ids on one vertex) must share a target; keep one of each."""
    _, first, inverse = np.unique(np.round(src, 9), axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    for i, j in enumerate(first[inverse]):
        if i != j and not np.allclose(dst[i], dst[j], atol=1e-9):
            raise CalibrationError(
                f"feature points {names[j]} and {names[i]} are the same point of the face but have different "
                f"targets {dst[j].tolist()} and {dst[i].tolist()}"
            )
    keep = np.sort(first)
    return src[keep], dst[keep]


def similarity_fit(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Best uniform scale s, rotation R and translation t with dst ≈ s·R·src + t (least squares, Umeyama 1991).

    Used for the parts that must stay rigid shapes under a warp (eyeballs stay spheres).
    """
    src = np.asarray(src, float)
    dst = np.asarray(dst, float)
    mu_s, mu_d = src.mean(0), dst.mean(0)
    a, b = src - mu_s, dst - mu_d
    var = (a**2).sum() / len(a)
    if var == 0:
        return 1.0, np.eye(3), mu_d - mu_s
    cov = b.T @ a / len(a)
    u, sig, vt = np.linalg.svd(cov)
    d = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[2, 2] = -1
    r = u @ d @ vt
    s = float(np.trace(np.diag(sig) @ d) / var)
    t = mu_d - s * r @ mu_s
    return s, r, t
