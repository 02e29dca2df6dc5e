"""High-level FAPs resolved into one low-level FAP vector per frame, as a decoder does.

* viseme (FAP 1): ``v1·blend/63 + v2·(1 − blend/63)``, viseme 0 = none (all zero);
* expression (FAP 2): ``e1·i1/63 + e2·i2/63``, expression 0 = neutral;
* the result adds the low-level FAPs 3–68 of the frame on top (this project's rule: the standard gives the
  high-level FAPs no normative values, see ../shared/spec/mpeg4-fba.md §7);
* ``viseme_def`` / ``expression_def`` = 1: this frame's low-level FAPs become that viseme's/expression's entry
  in the decoder's table from now on (the frame itself shows its low-level FAPs once, not twice);
* ``init_face`` = 1: held low-level values and the held viseme are reset to neutral before this frame applies
  (semantics recalled, UNVERIFIED);
* unsent FAPs: mask type 1 keeps the previous value; mask type 2 (``FapSequence.interpolate``) fills a FAP by
  the default rule `interpolation_sources`: its left/right twin if sent this frame, else its inner/outer lip
  counterpart, else the counterpart's twin, else it holds. Copying the value is symmetric because twins
  share sign conventions (positive stretch widens either corner, positive yaw turns both eyes one way).

The tables come from a `Library` (assets/library/visemes.json and expressions.json, versioned JSON).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from codec.atomic import atomic_write
from codec.errors import FbaError
from codec.faps import FAPS, N_FAPS, fap, twin
from codec.highlevel import EXPRESSIONS, MAX_BLEND, N_EXPRESSIONS, N_VISEMES, VISEMES
from codec.sequence import FapSequence
from muscles.versioned import declare, read_json

LIBRARY_FILE = declare("fba-studio-library", 1)
FORMAT, SCHEMA_VERSION = LIBRARY_FILE.name, LIBRARY_FILE.version
LIBRARY_DIR = Path(__file__).resolve().parents[1] / "assets" / "library"

#: Inner lip FAPs (group 2) and their outer counterparts (group 8), for the mask-type-2 default rule and
#: `couple_lips`. Each pair shares its unit and its sign convention.
INNER_OUTER = {4: 51, 5: 52, 6: 53, 7: 54, 8: 55, 9: 56, 10: 57, 11: 58, 12: 59, 13: 60}
_COUNTERPART = {**INNER_OUTER, **{o: i for i, o in INNER_OUTER.items()}}
#: The FAPs a viseme_def captures: jaw, lips and tongue (groups 2, 6, 8).
VISEME_FAPS = tuple(f.number for f in FAPS if f.group in (2, 6, 8))
EXPRESSION_FAPS = tuple(range(3, N_FAPS + 1))


class LibraryError(FbaError):
    """A viseme/expression library file that cannot be used; the message names the file and the field."""


def lip_counterpart(number: int) -> "int | None":
    """The inner lip FAP's outer counterpart, or the outer one's inner (None for FAPs of other groups)."""
    return _COUNTERPART.get(number)


def interpolation_sources(number: int) -> list[int]:
    """FAPs whose values fill an unsent FAP under mask type 2, in order of preference (may be empty)."""
    out = []
    t = twin(number)
    if t is not None:
        out.append(t)
    c = lip_counterpart(number)
    if c is not None:
        out.append(c)
        tc = twin(c)
        if tc is not None:
            out.append(tc)
    return out


def couple_lips(f: np.ndarray) -> np.ndarray:
    """A zero inner lip FAP takes its outer counterpart's value, and the other way round (a copy).

    Why: the two contours are a lip's thickness apart at most and 1-3 mm at the corners, so moving one
    without the other folds the lip between them within a few tens of units (a corner's stretch at ±45 on
    both bundled heads), while the libraries and most streams move the two together. Xface's decoder
    applies the same fill-in (spec §1, non-normative); every deformer does (`Deformer.deform`). A FAP's own
    feature point still moves by value × FAPU: its counterpart's weight there is 0.
    """
    out = np.array(f, dtype=np.float64)
    for a, b in INNER_OUTER.items():
        if out[a - 1] == 0:
            out[a - 1] = f[b - 1]
        elif out[b - 1] == 0:
            out[b - 1] = f[a - 1]
    return out


@dataclass
class Library:
    """Visemes 1..14 and expressions 1..6 as length-68 FAP vectors (index 0/1 unused); entry 0 is all zero."""

    visemes: dict[int, np.ndarray] = field(default_factory=dict)
    expressions: dict[int, np.ndarray] = field(default_factory=dict)

    def viseme(self, number: int) -> np.ndarray:
        if not 0 <= number <= N_VISEMES:
            raise KeyError(f"no viseme {number} (0..{N_VISEMES})")
        return self.visemes.get(number, np.zeros(N_FAPS))

    def expression(self, number: int) -> np.ndarray:
        if not 0 <= number <= N_EXPRESSIONS:
            raise KeyError(f"no expression {number} (0..{N_EXPRESSIONS})")
        return self.expressions.get(number, np.zeros(N_FAPS))

    def copy(self) -> "Library":
        return Library(
            {k: v.copy() for k, v in self.visemes.items()}, {k: v.copy() for k, v in self.expressions.items()}
        )

    @classmethod
    def default(cls) -> "Library":
        return load_library(LIBRARY_DIR / "visemes.json", LIBRARY_DIR / "expressions.json")

    def save(
        self, visemes_path: "str | os.PathLike[str] | None", expressions_path: "str | os.PathLike[str] | None"
    ) -> None:
        if visemes_path is not None:
            atomic_write(visemes_path, _dump("visemes", self.visemes))
        if expressions_path is not None:
            atomic_write(expressions_path, _dump("expressions", self.expressions))


def _names(kind: str) -> dict[int, str]:
    return {v.number: v.name for v in VISEMES} if kind == "visemes" else {e.number: e.name for e in EXPRESSIONS}


def _dump(kind: str, table: dict[int, np.ndarray]) -> str:
    names = _names(kind)
    entries = []
    for number in sorted(table):
        vals = table[number]
        faps = {
            FAPS[i].name: (int(v) if float(v).is_integer() else float(v)) for i, v in enumerate(vals) if i >= 2 and v
        }
        entries.append({"number": number, "name": names[number], "faps": faps})
    head = {"format": FORMAT, "version": SCHEMA_VERSION, "kind": kind}
    lines = ",\n".join(f"  {json.dumps(e)}" for e in entries)
    return json.dumps(head)[:-1] + f', "entries": [\n{lines}\n]}}\n'


def parse_library_table(data: Any, kind: str, where: str) -> dict[int, np.ndarray]:
    """Validate one library file's JSON tree ("visemes" or "expressions"); LibraryError names the field."""
    top = N_VISEMES if kind == "visemes" else N_EXPRESSIONS
    LIBRARY_FILE.check(data, where, LibraryError)
    if data.get("kind") != kind:
        raise LibraryError(f"{where}: kind: must be {kind!r}, got {data.get('kind')!r}")
    entries = data.get("entries")
    if not isinstance(entries, list):
        raise LibraryError(f"{where}: entries: must be a list")
    out: dict[int, np.ndarray] = {}
    for i, e in enumerate(entries):
        p = f"{where}: entries[{i}]"
        if not isinstance(e, dict):
            raise LibraryError(f"{p}: must be an object")
        n = e.get("number")
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= top:
            raise LibraryError(f"{p}.number: must be 1..{top}, got {n!r}")
        if n in out:
            raise LibraryError(f"{p}.number: {n} is defined twice")
        faps = e.get("faps", {})
        if not isinstance(faps, dict):
            raise LibraryError(f"{p}.faps: must be an object {{FAP name: value}}")
        vec = np.zeros(N_FAPS)
        for name, v in faps.items():
            try:
                f = fap(name)
            except KeyError:
                raise LibraryError(f"{p}.faps.{name}: no such FAP") from None
            if f.is_high_level:
                raise LibraryError(f"{p}.faps.{name}: a library entry holds low-level FAPs (3..68) only")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise LibraryError(f"{p}.faps.{name}: must be a number, got {v!r}")
            vec[f.index] = float(v)
        out[n] = vec
    return out


def load_library(visemes_path: "str | os.PathLike[str]", expressions_path: "str | os.PathLike[str]") -> Library:
    tables = []
    for path, kind in ((visemes_path, "visemes"), (expressions_path, "expressions")):
        tables.append(parse_library_table(read_json(path, LibraryError, "library file"), kind, str(path)))
    return Library(*tables)


def _weight(value: float) -> float:
    """value/63, the field clamped to 0..63 first: a decoded stream may carry 64..75 (spec 5.6's symbol·q at the
    top level, docs/codec.md), which means "fully", not more than fully."""
    return min(max(float(value), 0.0), MAX_BLEND) / MAX_BLEND


def blend_viseme(library: Library, select1: int, select2: int, blend: float) -> np.ndarray:
    """The paper's viseme blend: v1·blend/63 + v2·(1 − blend/63), blend clamped to 0..63."""
    t = _weight(blend)
    return library.viseme(int(select1)) * t + library.viseme(int(select2)) * (1.0 - t)


def blend_expression(library: Library, select1: int, intensity1: float, select2: int, intensity2: float) -> np.ndarray:
    """The paper's expression blend: e1·i1/63 + e2·i2/63, intensities clamped to 0..63."""
    return (library.expression(int(select1)) * _weight(intensity1)
            + library.expression(int(select2)) * _weight(intensity2))  # fmt: skip


def contributions(
    viseme: tuple[int, int, float] | None = None,
    expression: tuple | None = None,
    library: Library | None = None,
) -> dict[str, np.ndarray]:
    """What the high-level FAPs add to each low-level FAP: {"viseme": (68,), "expression": (68,)}."""
    lib = library if library is not None else default_library()
    out = {"viseme": np.zeros(N_FAPS), "expression": np.zeros(N_FAPS)}
    if viseme is not None:
        out["viseme"] = blend_viseme(lib, *viseme)
    if expression is not None:
        e = tuple(expression) + (0, 0) if len(expression) == 2 else tuple(expression)
        out["expression"] = blend_expression(lib, *e[:4])
    return out


def resolve_pose(
    low_level68: "np.ndarray | None" = None,
    viseme: tuple[int, int, float] | None = None,
    expression: tuple | None = None,
    library: Library | None = None,
) -> np.ndarray:
    """One pose for the editor: low-level FAPs plus the blended viseme and expression (float (68,))."""
    base = np.zeros(N_FAPS) if low_level68 is None else np.asarray(low_level68, dtype=np.float64).copy()
    base[:2] = 0.0
    c = contributions(viseme, expression, library)
    return base + c["viseme"] + c["expression"]


_DEFAULT: Library | None = None


def default_library() -> Library:
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = Library.default()
    return _DEFAULT


@dataclass
class DecoderState:
    """What a decoder carries from frame to frame: held values, held high-level fields, its own tables."""

    library: Library
    frame: int = -1
    sequence_id: int = 0
    low: np.ndarray = field(default_factory=lambda: np.zeros(N_FAPS))
    viseme: tuple[int, int, int, int] = (0, 0, 0, 0)
    expression: tuple[int, int, int, int, int, int] = (0, 0, 0, 0, 0, 0)


class FrameResolver:
    """(FapSequence, frame index, decoder state) -> one low-level FAP vector (float (68,)).

    Playing forwards advances the state one frame at a time; seeking replays from the start (each frame
    costs microseconds), so the answer for frame i never depends on what was shown before.
    """

    def __init__(self, library: Library | None = None) -> None:
        self.library = library if library is not None else default_library()

    def new_state(self) -> DecoderState:
        return DecoderState(self.library.copy())

    def resolve(self, seq: FapSequence, i: int, state: DecoderState | None = None) -> np.ndarray:
        if not 0 <= i < len(seq):
            raise IndexError(f"frame index {i} outside 0..{len(seq) - 1}")
        if state is None:
            state = self.new_state()
        if state.sequence_id != id(seq) or state.frame >= i:
            fresh = self.new_state()
            state.library, state.frame, state.low = fresh.library, -1, fresh.low
            state.viseme, state.expression, state.sequence_id = fresh.viseme, fresh.expression, id(seq)
        out = None
        for k in range(state.frame + 1, i + 1):
            out = self._step(seq, k, state)
        state.frame = i
        return out

    def resolve_all(self, seq: FapSequence) -> np.ndarray:
        """Every frame (F,68), in one forward pass."""
        state = self.new_state()
        state.sequence_id = id(seq)
        out = np.zeros((len(seq), N_FAPS))
        for k in range(len(seq)):
            out[k] = self._step(seq, k, state)
            state.frame = k
        return out

    def _step(self, seq: FapSequence, k: int, st: DecoderState) -> np.ndarray:
        mask = seq.mask[k]
        if mask[1]:
            st.expression = tuple(int(x) for x in seq.expression[k])
        if mask[1] and st.expression[4]:  # init_face: back to neutral before this frame's FAPs
            st.low = np.zeros(N_FAPS)
            st.viseme = (0, 0, 0, 0)
        sent = mask.copy()
        sent[:2] = False
        low = st.low.copy()
        low[sent] = seq.values[k, sent]
        for idx in np.nonzero(seq.interpolate[k] & ~sent)[0]:
            if idx < 2:
                continue
            for src in interpolation_sources(int(idx) + 1):
                if sent[src - 1]:
                    low[idx] = seq.values[k, src - 1]
                    break
        low[:2] = 0.0
        st.low = low
        if mask[0]:
            st.viseme = tuple(int(x) for x in seq.viseme[k])
        s1, s2, blend, vdef = st.viseme
        e1, i1, e2, i2, _init, edef = st.expression
        lib = st.library
        extra = np.zeros(N_FAPS)
        if mask[0] and vdef and 1 <= s1 <= N_VISEMES:
            entry = np.zeros(N_FAPS)
            ids = np.array(VISEME_FAPS) - 1
            entry[ids] = low[ids]
            lib.visemes[s1] = entry
            st.viseme = (0, 0, 0, 0)  # the frame's own FAPs realise it; held afterwards, it must not add twice
        else:
            extra += blend_viseme(lib, s1, s2, blend)
        if mask[1] and edef and 1 <= e1 <= N_EXPRESSIONS:
            entry = np.zeros(N_FAPS)
            ids = np.array(EXPRESSION_FAPS) - 1
            entry[ids] = low[ids]
            lib.expressions[e1] = entry
            st.expression = (0, 0, 0, 0, 0, 0)
        else:
            extra += blend_expression(lib, e1, i1, e2, i2)
        return low + extra
