"""The editor's pose: the one FAP frame being edited, as an evented model with no Qt.

Widgets show and edit it; the window listens to `changed` and re-renders. The sequence part of
the editor (timeline) writes whole frames with `set_frame`. Keeping the state here, outside Qt,
lets every edit a user makes be replayed and tested headless (napari-style).

One representation: `values` is the length-68 int64 FAP vector in FAPU (index 0 and 1 unused),
`viseme` the 4 fields of `codec.sequence.VISEME_FIELDS`, `expression` the 6 of
`codec.sequence.EXPRESSION_FIELDS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from psygnal import Signal

from codec.faps import FAPS, GROUPS, N_FAPS, fap, low_level_values, twin
from codec.highlevel import MAX_BLEND, N_EXPRESSIONS, N_VISEMES
from codec.sequence import EXPRESSION_FIELDS, VISEME_FIELDS


@dataclass(frozen=True)
class PoseState:
    """An immutable snapshot of a pose (what undo commands and the project file store)."""

    values: tuple[int, ...]
    viseme: tuple[int, ...]
    expression: tuple[int, ...]

    @classmethod
    def neutral(cls) -> "PoseState":
        return cls((0,) * N_FAPS, (0, 0, 0, 0), (0, 0, 0, 0, 0, 0))

    def to_json(self) -> dict:
        """Sparse low-level values (by FAP name) plus the named high-level fields."""
        return {
            "faps": {FAPS[i].name: v for i, v in enumerate(self.values) if v and i >= 2},
            "viseme": dict(zip(VISEME_FIELDS, self.viseme, strict=True)),
            "expression": dict(zip(EXPRESSION_FIELDS, self.expression, strict=True)),
        }

    @classmethod
    def from_json(cls, data: object, where: str = "pose") -> "PoseState":
        """Inverse of `to_json`; ValueError names the offending field (`where.faps.open_jaw`)."""
        if not isinstance(data, dict):
            raise ValueError(f"{where}: expected an object, got {type(data).__name__}")
        values = [0] * N_FAPS
        for number, v in low_level_values(data.get("faps", {}), f"{where}.faps").items():
            values[number - 1] = v
        vis = _fields(data.get("viseme", {}), VISEME_FIELDS, f"{where}.viseme")
        expr = _fields(data.get("expression", {}), EXPRESSION_FIELDS, f"{where}.expression")
        return cls(tuple(values), vis, expr)


def _fields(data: object, names: tuple[str, ...], where: str) -> tuple[int, ...]:
    if not isinstance(data, dict):
        raise ValueError(f"{where}: expected an object with fields {', '.join(names)}")
    unknown = set(data) - set(names)
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {', '.join(sorted(unknown))}")
    out = []
    for n in names:
        v = data.get(n, 0)
        if not isinstance(v, int) or isinstance(v, bool):
            raise ValueError(f"{where}.{n}: expected an integer, got {v!r}")
        out.append(v)
    return tuple(out)


#: the weight a viseme or expression pick sets when its own is 0 (full: what the library's pose shows)
VISIBLE_WEIGHT = MAX_BLEND


def mirror_sign(number: int) -> int:
    """+1 or -1: the factor that turns a FAP's value into its twin's value for a mirror-image pose.

    Twins whose +directions are mirror images in x (stretch_l 'left' / stretch_r 'right', or both
    'up') take the same value; twins whose directions are equal in x (yaw_l and yaw_r, both
    'left') take the negated value, so the right side is the left side's reflection.
    """
    other = twin(number)
    if other is None:
        raise KeyError(f"FAP {number} ({fap(number).name}) has no left/right twin")
    d, t = fap(number).direction, fap(other).direction
    mirrored = d * np.array([-1.0, 1.0, 1.0])
    return -1 if np.allclose(t, -mirrored) and np.any(mirrored) else 1


def clamp_range(number: int, value: float) -> int:
    """Round and clamp to the range the program accepts for that FAP (the FAP panel's full range)."""
    lo, hi = fap(number).accepted_range
    return int(round(min(max(value, lo), hi)))


class PoseModel:
    """The current frame. `changed` fires once per effective edit (no-op edits stay silent).

    `mirror` is the FAP panel's left/right link: while on, setting a FAP that has a twin also sets
    the twin to the mirrored value (`mirror_sign`).
    """

    changed = Signal()

    def __init__(self) -> None:
        self.values = np.zeros(N_FAPS, np.int64)
        self.viseme = np.zeros(4, np.int64)
        self.expression = np.zeros(6, np.int64)
        self.mirror = False

    # -- whole frames (undo, the timeline, the project file) --------------------------------
    def set_frame(self, values68, viseme4=None, expression6=None) -> None:
        """Write a whole frame; fields given as None keep their value."""
        v = np.asarray(values68, dtype=np.int64).reshape(N_FAPS).copy()
        v[:2] = 0
        vis = self.viseme if viseme4 is None else np.asarray(viseme4, dtype=np.int64).reshape(4)
        expr = self.expression if expression6 is None else np.asarray(expression6, dtype=np.int64).reshape(6)
        same = np.array_equal(v, self.values) and np.array_equal(vis, self.viseme)
        if same and np.array_equal(expr, self.expression):
            return
        self.values, self.viseme, self.expression = v, vis.copy(), expr.copy()
        self.changed.emit()

    def state(self) -> PoseState:
        return PoseState(
            tuple(int(x) for x in self.values), tuple(int(x) for x in self.viseme),
            tuple(int(x) for x in self.expression),
        )

    def restore(self, state: PoseState) -> None:
        self.set_frame(state.values, state.viseme, state.expression)

    # -- single edits (the panels) -----------------------------------------------------------
    def with_fap(self, number: int, value: int) -> PoseState:
        """The state after setting one low-level FAP (and, when `mirror` is on, its twin)."""
        f = fap(number)
        if f.is_high_level:
            raise ValueError(f"FAP {number} ({f.name}) is high level: use the viseme/expression fields")
        values = list(self.state().values)
        values[f.index] = int(value)
        if self.mirror and twin(number) is not None:
            other = twin(number)
            values[other - 1] = clamp_range(other, mirror_sign(number) * int(value))
        return PoseState(tuple(values), self.state().viseme, self.state().expression)

    def set_fap(self, number: int, value: int) -> None:
        self.restore(self.with_fap(number, value))

    def with_viseme(self, **fields: int) -> PoseState:
        vis = list(self.state().viseme)
        for k, v in fields.items():
            vis[VISEME_FIELDS.index(k)] = int(v)
        _check_highlevel(vis, VISEME_FIELDS, (N_VISEMES, N_VISEMES, MAX_BLEND, 1), "viseme")
        s = self.state()
        return PoseState(s.values, tuple(vis), s.expression)

    def visible_default(self, kind: str, name: str, value: int) -> dict[str, int]:
        """The weight a pick also sets: picking a viseme (select1) or an expression while its blend or
        intensity is 0 would show nothing, so the pick sets it to 63 unless the user has set one."""
        if not value:
            return {}
        if kind == "viseme" and name == "select1" and self.viseme[VISEME_FIELDS.index("blend")] == 0:
            return {"blend": VISIBLE_WEIGHT}
        if kind == "expression" and name in ("select1", "select2"):
            weight = "intensity" + name[-1]
            if self.expression[EXPRESSION_FIELDS.index(weight)] == 0:
                return {weight: VISIBLE_WEIGHT}
        return {}

    def with_expression(self, **fields: int) -> PoseState:
        expr = list(self.state().expression)
        for k, v in fields.items():
            expr[EXPRESSION_FIELDS.index(k)] = int(v)
        limits = (N_EXPRESSIONS, MAX_BLEND, N_EXPRESSIONS, MAX_BLEND, 1, 1)
        _check_highlevel(expr, EXPRESSION_FIELDS, limits, "expression")
        s = self.state()
        return PoseState(s.values, s.viseme, tuple(expr))

    def with_reset(self, numbers) -> PoseState:
        """The state with the given low-level FAPs back at 0 (per-FAP and per-group reset)."""
        values = list(self.state().values)
        for n in numbers:
            values[fap(n).index] = 0
        s = self.state()
        return PoseState(tuple(values), s.viseme, s.expression)

    def with_group_reset(self, group: int) -> PoseState:
        g = GROUPS[group - 1]
        s = self.with_reset([f.number for f in g.faps if not f.is_high_level])
        if group == 1:
            s = PoseState(s.values, (0, 0, 0, 0), (0, 0, 0, 0, 0, 0))
        return s


def _check_highlevel(vals, names, limits, what) -> None:
    for v, n, hi in zip(vals, names, limits, strict=True):
        if not 0 <= v <= hi:
            raise ValueError(f"{what}.{n} = {v} is outside 0..{hi}")
