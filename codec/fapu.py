"""FAPU: the facial animation parameter units, fractions of distances on the neutral face.

Spec section 2: ES0 = 3.5.x - 3.6.x, ENS0 = 3.5.y - 9.15.y, MNS0 = 9.15.y - 2.2.y,
MW0 = 8.3.x - 8.4.x, IRISD0 = 3.1.y - 3.3.y; each unit is its distance / 1024; AU = 1e-5 rad.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

AU = 1e-5  # radians per angle unit

#: FAPU kind -> (point a, point b, axis): distance0 = a[axis] - b[axis].
FAPU_POINTS: dict[str, tuple[str, str, int]] = {
    "ES": ("3.5", "3.6", 0),
    "ENS": ("3.5", "9.15", 1),
    "MNS": ("9.15", "2.2", 1),
    "MW": ("8.3", "8.4", 0),
    "IRISD": ("3.1", "3.3", 1),
}


class FapuError(ValueError):
    """The feature points cannot give a usable FAPU (missing points or a zero distance)."""


@dataclass(frozen=True)
class Fapu:
    """Units in model units per FAP unit (distance0 / 1024), and AU in radians."""

    ES: float
    ENS: float
    MNS: float
    MW: float
    IRISD: float
    AU: float = AU

    def __getitem__(self, kind: str) -> float:
        if kind not in ("ES", "ENS", "MNS", "MW", "IRISD", "AU"):
            raise KeyError(f"no FAPU kind {kind!r}")
        return getattr(self, kind)

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def scaled(self, factor: float) -> "Fapu":
        return Fapu(*(getattr(self, k) * factor for k in FAPU_POINTS), AU=self.AU)

    def per_fap(self) -> np.ndarray:
        """Length-68 array: the unit of each FAP (0 for the high-level FAPs 1 and 2)."""
        from codec.faps import FAPS

        return np.array([0.0 if f.unit == "-" else self[f.unit] for f in FAPS])

    @classmethod
    def from_feature_points(cls, points: Mapping[str, "np.ndarray | tuple[float, float, float]"]) -> "Fapu":
        """FAPU from neutral feature-point coordinates (id -> xyz). Raises FapuError naming what is missing."""
        missing = {k: [p for p in pts[:2] if p not in points] for k, pts in FAPU_POINTS.items()}
        missing = {k: v for k, v in missing.items() if v}
        if missing:
            detail = "; ".join(f"{k} needs {', '.join(v)}" for k, v in missing.items())
            raise FapuError(f"missing feature points for FAPU: {detail}")
        values = {}
        for kind, (a, b, axis) in FAPU_POINTS.items():
            d0 = float(np.asarray(points[a], dtype=float)[axis] - np.asarray(points[b], dtype=float)[axis])
            if not d0 > 0:
                raise FapuError(f"degenerate FAPU {kind}: {a} - {b} along {'xyz'[axis]} is {d0:g}, must be positive")
            values[kind] = d0 / 1024.0
        return cls(**values)
