"""CANDIDE-3 ``.wfm`` files (J. Ahlberg, Linköping University), read into arrays; the project ships none.

Supported structure (sections start with a ``# NAME:`` header line; other ``#`` lines are comments)::

    # VERTEX LIST:            N, then N lines "x y z"
    # FACE LIST:              M, then M lines "i j k" (0-based vertex ids)
    # ANIMATION UNITS LIST:   K, then K units: "# name" comment, n, then n lines "vertex dx dy dz"
    # SHAPE UNITS LIST:       K, then K units, same layout
    # ANIMATION PARAMETERS:   K, then K lines "unit value"
    # SHAPE PARAMETERS:       K, then K lines "unit value"
    # TEXTURE:                T, then T lines "vertex u v", then a line with the texture file name (if T > 0)
    # GLOBAL MOTION:          3 lines: rotation, scale, translation
    # FEATURE POINTS:         F, then F lines "vertex group.index"  (this project's extension, see below)
    # END OF FILE

The layout follows the format as public CANDIDE readers document it (for instance WinCandide's ``Model.cpp``
comment); no CANDIDE file was available to check against, so the details are UNVERIFIED against a real
``candide3.wfm``. Any section but the vertex and face lists may be absent.

MPEG-4 feature points: CANDIDE-3's documentation lists which vertex is which FDP point in a table, not in the
file. Where a file does carry a mapping, we read it from a ``# FEATURE POINTS:`` (or ``# MPEG-4 FEATURE
POINTS:``) section; otherwise the user supplies a feature-point file naming vertex ids (``muscles.faces.featurefile``).

CANDIDE's axes are the standard's (+x the face's left, +y up, +z towards the viewer), in its own units; they
are kept as they are (the FAPU make animation independent of units). Texture coordinates are read but a
FaceMesh has no place for them yet, so an imported CANDIDE face is drawn in the default face's colours.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codec.errors import FbaError
from codec.fdp import FEATURE_POINT_IDS


class CandideError(FbaError):
    """A malformed .wfm file; the message starts with ``file:line``."""

    def __init__(self, path: str, line: int | None, message: str) -> None:
        self.path, self.line, self.detail = path, line, message
        super().__init__(f"{path}:{line}: {message}" if line is not None else f"{path}: {message}")


@dataclass
class CandideUnit:
    """One animation or shape unit: a displacement per listed vertex, applied times its parameter."""

    name: str
    vertices: np.ndarray  # (k,) int
    offsets: np.ndarray  # (k, 3) float


@dataclass
class CandideModel:
    path: str
    vertices: np.ndarray  # (N, 3) float, the file's base shape
    triangles: np.ndarray  # (M, 3) int
    animation_units: list[CandideUnit] = field(default_factory=list)
    shape_units: list[CandideUnit] = field(default_factory=list)
    animation_params: dict[int, float] = field(default_factory=dict)
    shape_params: dict[int, float] = field(default_factory=dict)
    texcoords: np.ndarray | None = None  # (N, 2), NaN where the file gives none
    texture_file: str | None = None
    global_motion: np.ndarray | None = None  # (3, 3): rotation, scale, translation rows
    feature_points: dict[str, int] = field(default_factory=dict)

    def shaped(self, animate: bool = False) -> np.ndarray:
        """The base shape plus the file's shape parameters (and animation parameters if ``animate``)."""
        out = self.vertices.copy()
        for params, units in [(self.shape_params, self.shape_units)] + (
            [(self.animation_params, self.animation_units)] if animate else []
        ):
            for idx, value in params.items():
                u = units[idx]
                np.add.at(out, u.vertices, value * u.offsets)
        return out


_HEADERS = {
    "VERTEX LIST": "vertices",
    "FACE LIST": "faces",
    "ANIMATION UNITS LIST": "aus",
    "SHAPE UNITS LIST": "sus",
    "ANIMATION PARAMETERS": "aps",
    "SHAPE PARAMETERS": "sps",
    "TEXTURE": "texture",
    "GLOBAL MOTION": "motion",
    "FEATURE POINTS": "fps",
    "MPEG-4 FEATURE POINTS": "fps",
    "END OF FILE": "end",
}


def _header(line: str) -> str | None:
    s = line.strip()
    if not s.startswith("#"):
        return None
    body = s[1:].strip()
    name = body[:-1].strip().upper() if body.endswith(":") else body.upper()
    if name in _HEADERS and (body.endswith(":") or name == "END OF FILE"):
        return _HEADERS[name]
    return None


class _Cursor:
    """Data lines of one section with their line numbers; comment lines kept for unit names."""

    def __init__(self, path: str, section: str, lines: list[tuple[int, str]], header_line: int) -> None:
        self.path, self.section, self.lines, self.i, self.header_line = path, section, lines, 0, header_line

    def _fail(self, n: int | None, msg: str) -> CandideError:
        return CandideError(self.path, n, f"{self.section}: {msg}")

    def comments(self) -> list[str]:
        out = []
        while self.i < len(self.lines) and self.lines[self.i][1].startswith("#"):
            out.append(self.lines[self.i][1].lstrip("#").strip())
            self.i += 1
        return out

    def next(self, what: str) -> tuple[int, list[str]]:
        self.comments()
        if self.i >= len(self.lines):
            last = self.lines[-1][0] if self.lines else self.header_line
            raise self._fail(last, f"the section ends where {what} was expected")
        n, text = self.lines[self.i]
        self.i += 1
        return n, text.split()

    def count(self, what: str) -> int:
        n, tok = self.next(f"the number of {what}")
        if len(tok) != 1 or not tok[0].isdigit():
            raise self._fail(n, f"expected the number of {what}, got {' '.join(tok)!r}")
        return int(tok[0])

    def numbers(self, what: str, kinds: str) -> tuple[int, list]:
        n, tok = self.next(what)
        if len(tok) < len(kinds):
            raise self._fail(n, f"expected {what} ({len(kinds)} values), got {' '.join(tok)!r}")
        out = []
        for t, k in zip(tok, kinds, strict=False):
            try:
                out.append(int(t) if k == "i" else float(t))
            except ValueError:
                kind = "an integer" if k == "i" else "a number"
                raise self._fail(n, f"expected {what}, {t!r} is not {kind}") from None
        return n, out


def _units(cur: _Cursor, kind: str, n_vertices: int) -> list[CandideUnit]:
    out = []
    for k in range(cur.count(f"{kind} units")):
        names = cur.comments()
        count = cur.count(f"vertices of {kind} unit {k}")
        ids, offs = [], []
        for _ in range(count):
            n, (v, dx, dy, dz) = cur.numbers("'vertex dx dy dz'", "ifff")
            if not 0 <= v < n_vertices:
                raise cur._fail(n, f"{kind} unit {k}: vertex {v} out of range 0..{n_vertices - 1}")
            ids.append(v)
            offs.append((dx, dy, dz))
        out.append(CandideUnit(names[0] if names else f"{kind} unit {k}", np.array(ids, int),
                               np.array(offs, float).reshape(-1, 3)))
    return out


def _params(cur: _Cursor, units: list[CandideUnit], kind: str) -> dict[int, float]:
    out = {}
    for _ in range(cur.count(f"{kind} parameters")):
        n, (u, value) = cur.numbers("'unit value'", "if")
        if not 0 <= u < len(units):
            raise cur._fail(n, f"{kind} unit {u} does not exist (the file has {len(units)})")
        out[u] = value
    return out


def parse_wfm(text: str, path: str = "<string>") -> CandideModel:
    sections: dict[str, tuple[int, list[tuple[int, str]]]] = {}
    current: str | None = None
    for n, raw in enumerate(text.splitlines(), start=1):
        s = raw.strip()
        if not s:
            continue
        h = _header(s)
        if h == "end":
            break
        if h is not None:
            if h in sections:
                raise CandideError(path, n, f"section {s!r} appears twice")
            sections[h] = (n, [])
            current = h
        elif current is not None:
            sections[current][1].append((n, s))
    for need, title in (("vertices", "# VERTEX LIST:"), ("faces", "# FACE LIST:")):
        if need not in sections:
            raise CandideError(path, None, f"no {title} section: not a CANDIDE .wfm file")

    def cursor(key: str, title: str) -> _Cursor:
        n, lines = sections[key]
        return _Cursor(path, title, lines, n)

    cur = cursor("vertices", "VERTEX LIST")
    verts = [cur.numbers("'x y z'", "fff")[1] for _ in range(cur.count("vertices"))]
    vertices = np.array(verts, float).reshape(-1, 3)
    nv = len(vertices)
    if not np.isfinite(vertices).all():
        raise CandideError(path, sections["vertices"][0], "VERTEX LIST: coordinates must be finite")

    cur = cursor("faces", "FACE LIST")
    tris = []
    for _ in range(cur.count("faces")):
        n, tri = cur.numbers("'i j k'", "iii")
        bad = [v for v in tri if not 0 <= v < nv]
        if bad:
            raise cur._fail(n, f"vertex {bad[0]} out of range 0..{nv - 1}")
        tris.append(tri)
    model = CandideModel(path, vertices, np.array(tris, int).reshape(-1, 3))

    if "aus" in sections:
        model.animation_units = _units(cursor("aus", "ANIMATION UNITS LIST"), "animation", nv)
    if "sus" in sections:
        model.shape_units = _units(cursor("sus", "SHAPE UNITS LIST"), "shape", nv)
    if "aps" in sections:
        model.animation_params = _params(cursor("aps", "ANIMATION PARAMETERS"), model.animation_units, "animation")
    if "sps" in sections:
        model.shape_params = _params(cursor("sps", "SHAPE PARAMETERS"), model.shape_units, "shape")
    if "texture" in sections:
        cur = cursor("texture", "TEXTURE")
        t = cur.count("texture coordinates")
        if t:
            uv = np.full((nv, 2), np.nan)
            for _ in range(t):
                n, (v, u, w) = cur.numbers("'vertex u v'", "iff")
                if not 0 <= v < nv:
                    raise cur._fail(n, f"vertex {v} out of range 0..{nv - 1}")
                uv[v] = (u, w)
            model.texcoords = uv
            n, tok = cur.next("the texture file name")
            model.texture_file = " ".join(tok)
    if "motion" in sections:
        cur = cursor("motion", "GLOBAL MOTION")
        model.global_motion = np.array([cur.numbers("three numbers", "fff")[1] for _ in range(3)], float)
    if "fps" in sections:
        cur = cursor("fps", "FEATURE POINTS")
        known = set(FEATURE_POINT_IDS)
        for _ in range(cur.count("feature points")):
            n, tok = cur.next("'vertex group.index'")
            if len(tok) != 2 or not tok[0].isdigit():
                raise cur._fail(n, f"expected 'vertex group.index', got {' '.join(tok)!r}")
            v, fp = int(tok[0]), tok[1]
            if fp not in known:
                raise cur._fail(n, f"unknown feature point {fp!r} (ids are 2.1 .. 11.6)")
            if not 0 <= v < nv:
                raise cur._fail(n, f"vertex {v} out of range 0..{nv - 1}")
            if fp in model.feature_points:
                raise cur._fail(n, f"feature point {fp} given twice")
            model.feature_points[fp] = v
    return model


def read_wfm(path: "str | os.PathLike[str]") -> CandideModel:
    p = str(path)
    return parse_wfm(Path(p).read_text(encoding="latin-1"), p)
