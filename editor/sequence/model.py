"""The editor's animation state, with no Qt: the key track, the playhead, the selections, and the
edits as plain command objects (``redo``/``undo``) that the Qt side wraps in QUndoCommands.

Why apart from the widgets: every timeline edit a user makes is replayed and tested headless, and
the same document is what autosave and the project file store (under ``project.extras``).
"""

from __future__ import annotations

from collections.abc import Iterable
from fractions import Fraction
from typing import Any

import numpy as np
from psygnal import Signal

from codec.sequence import FapSequence, frame_rate
from muscles.keyframes import KeyframeError, KeyTrack
from muscles.versioned import declare

SEQUENCE_FILE = declare("fba-studio.sequence", 1)
#: curve numbers past the 68 FAPs for the high-level values: (label, field array, column)
HIGH_LEVEL_CURVES = {101: ("viseme blend", "viseme", 2), 102: ("expression intensity1", "expression", 1),
                     103: ("expression intensity2", "expression", 3)}


def curve_values(seq: FapSequence, number: int) -> np.ndarray:
    """A curve over the frames: a low-level FAP (3..68) or a high-level value (HIGH_LEVEL_CURVES)."""
    if number in HIGH_LEVEL_CURVES:
        _, name, col = HIGH_LEVEL_CURVES[number]
        return getattr(seq, name)[:, col]
    return seq.values[:, number - 1]


def _curve(n: int) -> bool:
    return 3 <= n <= 68 or n in HIGH_LEVEL_CURVES
EXTRAS_KEY = "sequence"


class SequenceDocument:
    """The animation being edited. ``changed`` fires after every edit of the track; ``playhead_changed``
    with the new frame; ``selection_changed`` when the selected keys or FAPs change."""

    changed = Signal()
    playhead_changed = Signal(int)
    selection_changed = Signal()

    def __init__(self, track: KeyTrack | None = None, source: str | None = None) -> None:
        self.track = track if track is not None else KeyTrack(100)
        self.source = source  # the file it came from, if any
        self.stream: bytes | None = None  # the bitstream it was decoded from or last saved to
        self.playhead = 0
        self.selected_keys: set[int] = set()
        self.selected_faps: list[int] = []  # FAP numbers shown as curves
        self.revision = 0
        self._cache: tuple[int, FapSequence] | None = None

    # ---------------------------------------------------------------- derived
    @property
    def length(self) -> int:
        return self.track.length

    @property
    def fps(self) -> float:
        return float(self.track.fps)

    def sequence(self) -> FapSequence:
        """Every frame of the animation, cached until the next edit."""
        if self._cache is None or self._cache[0] != self.revision:
            self._cache = (self.revision, self.track.to_sequence())
        return self._cache[1]

    def frame(self, index: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        seq = self.sequence()
        i = min(max(int(index), 0), len(seq) - 1)
        return seq.values[i], seq.viseme[i], seq.expression[i]

    # ---------------------------------------------------------------- state changes
    def touch(self) -> None:
        """Call after changing the track: drops the cache, prunes selections, emits ``changed``."""
        self.revision += 1
        self._cache = None
        stale = self.selected_keys - set(self.track.frames)
        if stale:
            self.selected_keys -= stale
            self.selection_changed.emit()
        if self.playhead >= self.length:
            self.set_playhead(self.length - 1)
        self.changed.emit()

    def set_playhead(self, frame: int) -> int:
        f = min(max(int(frame), 0), self.length - 1)
        if f != self.playhead:
            self.playhead = f
            self.playhead_changed.emit(f)
        return f

    def select_keys(self, frames: Iterable[int], add: bool = False) -> None:
        new = {int(f) for f in frames if int(f) in self.track}
        new = (self.selected_keys | new) if add else new
        if new != self.selected_keys:
            self.selected_keys = new
            self.selection_changed.emit()

    def select_faps(self, numbers: Iterable[int]) -> None:
        new = [int(n) for n in numbers if _curve(int(n))]
        if new != self.selected_faps:
            self.selected_faps = new
            self.selection_changed.emit()

    def replace(self, track: KeyTrack, source: str | None = None, stream: bytes | None = None) -> None:
        """Load a whole new animation (opening a file): not an undoable edit. With no FAPs picked for
        the curves yet, the three that move most are picked."""
        self.track, self.source, self.stream = track, source, stream
        self.selected_keys = set()
        self.playhead = 0
        self.touch()
        if not self.selected_faps:
            self.select_faps(self.most_moving_faps(3))
        self.playhead_changed.emit(0)

    def most_moving_faps(self, n: int) -> list[int]:
        """Up to ``n`` low-level FAP numbers with the largest spread over the animation (none that stand still)."""
        seq = self.sequence()
        if not len(seq):
            return []
        spread = np.ptp(seq.values[:, 2:], axis=0)
        order = [int(i) + 3 for i in np.argsort(-spread, kind="stable") if spread[i] > 0]
        return sorted(order[:n])

    # ---------------------------------------------------------------- persistence
    def to_dict(self) -> dict[str, Any]:
        return {
            **SEQUENCE_FILE.header(),
            "track": self.track.to_dict(),
            "playhead": self.playhead,
            "selected_faps": list(self.selected_faps),
            "source": self.source,
        }

    @classmethod
    def from_dict(cls, data: Any, where: str = "sequence") -> "SequenceDocument":
        SEQUENCE_FILE.check(data, where, KeyframeError)
        doc = cls(KeyTrack.from_dict(data.get("track"), f"{where}.track"), data.get("source"))
        faps = data.get("selected_faps", [])
        if not isinstance(faps, list) or not all(isinstance(n, int) for n in faps):
            raise KeyframeError(f"{where}.selected_faps: expected a list of FAP numbers")
        doc.selected_faps = [n for n in faps if _curve(n)]
        ph = data.get("playhead", 0)
        doc.playhead = min(max(int(ph), 0), doc.length - 1) if isinstance(ph, int) else 0
        return doc


# -------------------------------------------------------------------- commands
class Command:
    """An undoable edit of a SequenceDocument. ``redo`` applies it (also the first time)."""

    text = "edit"
    merge_id = -1  # commands with the same id >= 0 and ``can_merge`` fold into one undo step

    def __init__(self, doc: SequenceDocument) -> None:
        self.doc = doc

    def redo(self) -> None:
        raise NotImplementedError

    def undo(self) -> None:
        raise NotImplementedError

    def can_merge(self, other: "Command") -> bool:
        return False

    def merge(self, other: "Command") -> None:
        raise NotImplementedError


class RecordKey(Command):
    """Record a pose as the key at a frame (replacing a key already there)."""

    def __init__(self, doc, frame: int, values, viseme=None, expression=None, interp: str | None = None) -> None:
        super().__init__(doc)
        self.frame = int(frame)
        self.args = (np.array(values), None if viseme is None else np.array(viseme),
                     None if expression is None else np.array(expression), interp)
        self.text = f"record key at frame {self.frame}"
        self._old = None
        self._old_length = doc.track.length

    def redo(self) -> None:
        t = self.doc.track
        self._old = t[self.frame].copy() if self.frame in t else None
        self._old_length = t.length
        self._active = t.active_mask()
        t.record(self.frame, *self.args)
        self.doc.touch()

    def undo(self) -> None:
        t = self.doc.track
        t.delete(self.frame)
        if self._old is not None:
            t.put(self._old)
        t.length = self._old_length
        t.deactivate(t.active_mask() & ~self._active)  # FAPs this key made the other keys transmit
        self.doc.touch()


class DeleteKeys(Command):
    def __init__(self, doc, frames: Iterable[int]) -> None:
        super().__init__(doc)
        self.frames = sorted(int(f) for f in frames)
        for f in self.frames:
            doc.track[f]  # noqa: B018  (KeyframeError names a missing key now, not at redo)
        self.text = f"delete {len(self.frames)} key(s)"
        self._keys: list = []

    def redo(self) -> None:
        self._keys = [self.doc.track.delete(f) for f in self.frames]
        self.doc.touch()

    def undo(self) -> None:
        for k in self._keys:
            self.doc.track.put(k)
        self.doc.touch()


class MoveKeys(Command):
    """Shift several keys together by ``delta`` frames (the selection follows them)."""

    def __init__(self, doc, frames: Iterable[int], delta: int) -> None:
        super().__init__(doc)
        self.frames = sorted(int(f) for f in frames)
        self.delta = int(doc_delta_checked(doc, self.frames, int(delta)))
        self.text = f"move {len(self.frames)} key(s) by {self.delta:+d}"
        self._old_length = doc.track.length

    def redo(self) -> None:
        self._old_length = self.doc.track.length
        new = self.doc.track.move(self.frames, self.delta)
        self.doc.selected_keys = set(new)
        self.doc.touch()
        self.doc.selection_changed.emit()

    def undo(self) -> None:
        self.doc.track.move([f + self.delta for f in self.frames], -self.delta)
        self.doc.track.length = self._old_length
        self.doc.selected_keys = set(self.frames)
        self.doc.touch()
        self.doc.selection_changed.emit()


def doc_delta_checked(doc: SequenceDocument, frames: list[int], delta: int) -> int:
    """Raise KeyframeError now (naming the frame) if the move cannot be made; returns delta."""
    probe = doc.track.copy()
    probe.move(frames, delta)
    return delta


class SetInterp(Command):
    def __init__(self, doc, frames: Iterable[int], interp: str) -> None:
        super().__init__(doc)
        self.frames = sorted(int(f) for f in frames)
        self.interp = interp
        self.text = f"{interp} interpolation on {len(self.frames)} key(s)"
        self._old: list[str] = []

    def redo(self) -> None:
        self._old = [self.doc.track.set_interp(f, self.interp) for f in self.frames]
        self.doc.touch()

    def undo(self) -> None:
        for f, old in zip(self.frames, self._old):
            self.doc.track.set_interp(f, old)
        self.doc.touch()


class SetKeyValue(Command):
    """Set one FAP of one key (editing a curve point). Successive edits of the same point during one
    drag merge into a single undo step."""

    merge_id = 8001

    def __init__(self, doc, frame: int, fap_number: int, value: int, drag: int | None = None) -> None:
        super().__init__(doc)
        self.frame, self.fap, self.value, self.drag = int(frame), int(fap_number), int(round(value)), drag
        self.text = f"set FAP {self.fap} at frame {self.frame}"
        self._old: tuple[int, bool] | None = None

    def redo(self) -> None:
        active = self.doc.track.active_mask()
        old = self.doc.track.set_value(self.frame, self.fap, self.value)
        if self._old is None:
            self._old, self._active = old, active
        self.doc.touch()

    def undo(self) -> None:
        assert self._old is not None
        t = self.doc.track
        t.restore_value(self.frame, self.fap, *self._old)
        t.deactivate(t.active_mask() & ~self._active)
        self.doc.touch()

    def can_merge(self, other: Command) -> bool:
        return (
            isinstance(other, SetKeyValue)
            and self.drag is not None
            and other.drag == self.drag
            and (other.frame, other.fap) == (self.frame, self.fap)
        )

    def merge(self, other: Command) -> None:
        assert isinstance(other, SetKeyValue)
        self.value = other.value


class SetLength(Command):
    def __init__(self, doc, length: int) -> None:
        super().__init__(doc)
        last = max(doc.track.frames, default=0)
        if length <= last:
            raise KeyframeError(f"the animation must be longer than its last key at frame {last}, asked {length}")
        self.length, self._old = int(length), doc.track.length
        self.text = f"length {self.length} frames"

    def redo(self) -> None:
        self.doc.track.length = self.length
        self.doc.touch()

    def undo(self) -> None:
        self.doc.track.length = self._old
        self.doc.touch()


class SetFps(Command):
    """The animation's frame rate (what playback runs at and what a saved stream carries)."""

    def __init__(self, doc, fps: "float | str") -> None:
        super().__init__(doc)
        try:
            self.fps = frame_rate(Fraction(str(fps)).limit_denominator(1001))
        except (ValueError, ZeroDivisionError):
            raise KeyframeError(f"frame rate must be a positive number, got {fps!r}") from None
        self._old = doc.track.fps
        self.text = f"frame rate {float(self.fps):g} fps"

    def redo(self) -> None:
        self.doc.track.fps = self.fps
        self.doc.touch()

    def undo(self) -> None:
        self.doc.track.fps = self._old
        self.doc.touch()


class ReplaceTrack(Command):
    """Put another track in place of the whole animation (key reduction), keeping the playhead."""

    def __init__(self, doc, track: KeyTrack, text: str) -> None:
        super().__init__(doc)
        self.new, self.old, self.text = track, doc.track, text

    def _set(self, track: KeyTrack) -> None:
        self.doc.track = track
        self.doc.selected_keys = set()
        self.doc.touch()
        self.doc.selection_changed.emit()

    def redo(self) -> None:
        self._set(self.new)

    def undo(self) -> None:
        self._set(self.old)
