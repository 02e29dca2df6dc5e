"""Feature-point files: where a particular face's FDP feature points are (the FDP's calibration data).

Two forms, one meaning (`FeaturePoints`):

* versioned JSON::

      {"format": "fba-feature-points", "version": 1, "units": "mm",
       "points": {"2.1": [0.0, -72.5, 12.0], "3.5": {"vertex": 812}}}

* text, one point a line, ``#`` starts a comment::

      2.1 0.0 -72.5 12.0      # group.index x y z
      3.5 vertex 812          # group.index vertex VERTEX_ID (a user mesh's own vertex)

A point is given either by coordinates (calibration targets, or a spot on a user mesh to be snapped
to its nearest vertex) or by a vertex id of the mesh it comes with. Errors name the file and line
(text) or the file and point (JSON).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codec.atomic import atomic_write
from codec.errors import FbaError
from codec.fdp import FEATURE_POINT_IDS, sort_key
from muscles.versioned import declare

FEATURES_FILE = declare("fba-feature-points", 1)
FORMAT, VERSION = FEATURES_FILE.name, FEATURES_FILE.version
_KNOWN = frozenset(FEATURE_POINT_IDS)


class FeatureFileError(FbaError):
    """A malformed feature-point file; the message starts with ``file:line`` or ``file, point X``."""

    def __init__(self, path: str, line: int | None, message: str, *, point: str | None = None) -> None:
        self.path, self.line, self.point, self.detail = path, line, point, message
        if line is not None:
            where = f"{path}:{line}"
        elif point is not None:
            where = f"{path}, point {point}"
        else:
            where = str(path)
        super().__init__(f"{where}: {message}")


@dataclass
class FeaturePoints:
    """Feature points by FDP id: coordinates (``coords``) and/or vertex ids (``vertices``); never both for one id.

    ``lines`` remembers where each point was written so that later checks (snapping, FAPU) can name the place.
    """

    coords: dict[str, np.ndarray] = field(default_factory=dict)
    vertices: dict[str, int] = field(default_factory=dict)
    path: str = "<memory>"
    lines: dict[str, int] = field(default_factory=dict)

    def ids(self) -> list[str]:
        return sorted({*self.coords, *self.vertices}, key=sort_key)

    def __len__(self) -> int:
        return len(self.coords) + len(self.vertices)

    def where(self, fp_id: str) -> str:
        """``file:line`` of a point when known, else ``file, point X``: the place to name in an error."""
        line = self.lines.get(fp_id)
        return f"{self.path}:{line}" if line is not None else f"{self.path}, point {fp_id}"

    @classmethod
    def from_coords(cls, coords: Mapping[str, "np.ndarray | tuple[float, float, float]"], path: str = "<memory>"):
        pts = cls(path=path)
        for k, v in coords.items():
            _check_id(k, path, None)
            pts.coords[k] = np.asarray(v, dtype=float).reshape(3)
        return pts


def _check_id(fp_id: str, path: str, line: int | None) -> None:
    if fp_id not in _KNOWN:
        raise FeatureFileError(path, line, f"unknown feature point {fp_id!r} (ids are group.index, 2.1 .. 11.6)",
                               point=None if line is not None else fp_id)


def _finite_xyz(values: list, path: str, line: int | None, fp_id: str) -> np.ndarray:
    try:
        xyz = [float(v) for v in values]
    except (TypeError, ValueError):
        raise FeatureFileError(path, line, f"point {fp_id}: coordinates must be numbers, got {values!r}",
                               point=fp_id) from None
    if not all(math.isfinite(v) for v in xyz):
        raise FeatureFileError(path, line, f"point {fp_id}: coordinates must be finite, got {values!r}", point=fp_id)
    return np.array(xyz, dtype=float)


def _vertex_id(value: object, path: str, line: int | None, fp_id: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, str)):
        raise FeatureFileError(path, line, f"point {fp_id}: vertex id must be an integer, got {value!r}", point=fp_id)
    try:
        vid = int(value)
    except ValueError:
        raise FeatureFileError(path, line, f"point {fp_id}: vertex id must be an integer, got {value!r}",
                               point=fp_id) from None
    if vid < 0:
        raise FeatureFileError(path, line, f"point {fp_id}: vertex id must be >= 0, got {vid}", point=fp_id)
    return vid


def parse_text(text: str, path: str = "<string>") -> FeaturePoints:
    """The text form: ``group.index x y z`` or ``group.index vertex N`` per line."""
    pts = FeaturePoints(path=path)
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tok = line.split()
        fp_id = tok[0]
        _check_id(fp_id, path, n)
        if fp_id in pts.lines:
            raise FeatureFileError(path, n, f"point {fp_id} given twice (first on line {pts.lines[fp_id]})")
        if len(tok) == 3 and tok[1].lower() == "vertex":
            pts.vertices[fp_id] = _vertex_id(tok[2], path, n, fp_id)
        elif len(tok) == 4:
            pts.coords[fp_id] = _finite_xyz(tok[1:], path, n, fp_id)
        else:
            raise FeatureFileError(
                path, n, f"point {fp_id}: expected 'group.index x y z' or 'group.index vertex N', got {line!r}"
            )
        pts.lines[fp_id] = n
    if not len(pts):
        raise FeatureFileError(path, None, "no feature points in the file")
    return pts


def parse_json(text: str, path: str = "<string>") -> FeaturePoints:
    """The versioned JSON form (see the module docstring)."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise FeatureFileError(path, e.lineno, f"not valid JSON: {e.msg} (column {e.colno})") from None
    if (problem := FEATURES_FILE.problem(doc)) is not None:
        raise FeatureFileError(path, None, problem)
    points = doc.get("points")
    if not isinstance(points, dict) or not points:
        raise FeatureFileError(path, None, "'points' must be a non-empty object of id -> [x, y, z] or {'vertex': N}")
    pts = FeaturePoints(path=path)
    for fp_id, value in points.items():
        _check_id(fp_id, path, None)
        if isinstance(value, list):
            if len(value) != 3:
                raise FeatureFileError(path, None, f"expected [x, y, z], got {len(value)} numbers", point=fp_id)
            pts.coords[fp_id] = _finite_xyz(value, path, None, fp_id)
        elif isinstance(value, dict) and set(value) == {"vertex"}:
            pts.vertices[fp_id] = _vertex_id(value["vertex"], path, None, fp_id)
        else:
            raise FeatureFileError(path, None, f"expected [x, y, z] or {{'vertex': N}}, got {value!r}", point=fp_id)
    return pts


def read_feature_points(path: "str | os.PathLike[str]") -> FeaturePoints:
    """Read either form; JSON is recognised by its content (a leading ``{``), not by the file's extension."""
    p = str(path)
    text = Path(p).read_text(encoding="utf-8")
    if text.lstrip().startswith("{"):
        return parse_json(text, p)
    return parse_text(text, p)


def format_text(pts: FeaturePoints) -> str:
    lines = ["# FBA Studio feature points: group.index x y z | group.index vertex N"]
    for fp_id in pts.ids():
        if fp_id in pts.vertices:
            lines.append(f"{fp_id} vertex {pts.vertices[fp_id]}")
        else:
            x, y, z = (float(v) for v in pts.coords[fp_id])
            lines.append(f"{fp_id} {x!r} {y!r} {z!r}")
    return "\n".join(lines) + "\n"


def format_json(pts: FeaturePoints, units: str = "mm") -> str:
    points: dict[str, object] = {}
    for fp_id in pts.ids():
        if fp_id in pts.vertices:
            points[fp_id] = {"vertex": int(pts.vertices[fp_id])}
        else:
            points[fp_id] = [float(v) for v in pts.coords[fp_id]]
    doc = {"format": FORMAT, "version": VERSION, "units": units, "points": points}
    return json.dumps(doc, indent=1) + "\n"


def write_feature_points(path: "str | os.PathLike[str]", pts: FeaturePoints, form: str | None = None) -> None:
    """Write atomically; ``form`` is "json" or "text" (default: "json" for a .json name, else "text")."""
    form = form or ("json" if str(path).lower().endswith(".json") else "text")
    if form not in ("json", "text"):
        raise ValueError(f"form must be 'json' or 'text', got {form!r}")
    atomic_write(path, format_json(pts) if form == "json" else format_text(pts))
