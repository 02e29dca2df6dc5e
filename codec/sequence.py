"""FapSequence: the one in-memory form of a FAP stream, shared by the text format, the
bitstream codec, the renderer and the editor.

A frame is a length-68 integer vector in FAPU (index 0 and 1 hold no low-level value), a
68-wide mask of what the frame transmits, and the high-level fields beside them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from codec.faps import FAPS, N_FAPS
from codec.highlevel import MAX_BLEND, N_EXPRESSIONS, N_VISEMES

VISEME_FIELDS = ("select1", "select2", "blend", "def")
EXPRESSION_FIELDS = ("select1", "intensity1", "select2", "intensity2", "init_face", "def")


def frame_rate(value: "float | int | str | Fraction") -> Fraction:
    """A frame rate as an exact Fraction: 25, "29.97", 30000/1001 (Fraction(30000, 1001))."""
    fr = value if isinstance(value, Fraction) else Fraction(str(value))
    if fr <= 0:
        raise ValueError(f"frame rate must be positive, got {value}")
    return fr


@dataclass
class FapSequence:
    """Frames x 68 FAP values in FAPU with per-frame masks and high-level fields.

    `interpolate` marks, per frame, FAPs that were not sent under mask type 2: the decoder
    (renderer) fills them by its interpolation rule instead of keeping the previous value.
    `frame_numbers` are the numbers the frames were stored under (a .fap file may skip).
    """

    values: np.ndarray
    mask: np.ndarray
    viseme: np.ndarray
    expression: np.ndarray
    fps: Fraction = Fraction(25)
    frame_numbers: np.ndarray | None = None
    interpolate: np.ndarray | None = None
    name: str = "untitled"
    comments: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        n = len(self.values)
        self.values = np.asarray(self.values, dtype=np.int64).reshape(n, N_FAPS)
        self.mask = np.asarray(self.mask, dtype=bool).reshape(n, N_FAPS)
        self.viseme = np.asarray(self.viseme, dtype=np.int64).reshape(n, 4)
        self.expression = np.asarray(self.expression, dtype=np.int64).reshape(n, 6)
        self.fps = frame_rate(self.fps)
        if self.frame_numbers is None:
            self.frame_numbers = np.arange(n, dtype=np.int64)
        self.frame_numbers = np.asarray(self.frame_numbers, dtype=np.int64).reshape(n)
        if self.interpolate is None:
            self.interpolate = np.zeros((n, N_FAPS), dtype=bool)
        self.interpolate = np.asarray(self.interpolate, dtype=bool).reshape(n, N_FAPS)

    @classmethod
    def empty(cls, n_frames: int, fps: "float | Fraction" = 25, name: str = "untitled") -> "FapSequence":
        return cls(
            values=np.zeros((n_frames, N_FAPS), np.int64),
            mask=np.zeros((n_frames, N_FAPS), bool),
            viseme=np.zeros((n_frames, 4), np.int64),
            expression=np.zeros((n_frames, 6), np.int64),
            fps=frame_rate(fps),
            name=name,
        )

    def __len__(self) -> int:
        return len(self.values)

    @property
    def n_frames(self) -> int:
        return len(self.values)

    @property
    def duration(self) -> float:
        """Seconds from the first frame to the end of the last, by the stored frame numbers."""
        if not len(self):
            return 0.0
        span = int(self.frame_numbers[-1] - self.frame_numbers[0]) + 1
        return float(span / self.fps)

    def copy(self) -> "FapSequence":
        return FapSequence(
            self.values.copy(),
            self.mask.copy(),
            self.viseme.copy(),
            self.expression.copy(),
            self.fps,
            self.frame_numbers.copy(),
            self.interpolate.copy(),
            self.name,
            list(self.comments),
        )

    def slice(self, start: int, stop: int) -> "FapSequence":
        s = slice(start, stop)
        return FapSequence(
            self.values[s].copy(),
            self.mask[s].copy(),
            self.viseme[s].copy(),
            self.expression[s].copy(),
            self.fps,
            self.frame_numbers[s].copy(),
            self.interpolate[s].copy(),
            self.name,
            list(self.comments),
        )

    def equals(self, other: "FapSequence") -> bool:
        """Same frames, masks, fields, frame numbers and rate (name and comments aside)."""
        return (
            len(self) == len(other)
            and self.fps == other.fps
            and np.array_equal(self.frame_numbers, other.frame_numbers)
            and np.array_equal(self.mask, other.mask)
            and np.array_equal(np.where(self.mask, self.values, 0), np.where(other.mask, other.values, 0))
            and np.array_equal(self.viseme * self.mask[:, :1], other.viseme * other.mask[:, :1])
            and np.array_equal(self.expression * self.mask[:, 1:2], other.expression * other.mask[:, 1:2])
        )

    def held(self) -> "FapSequence":
        """The stream as a decoder sees it: unsent FAPs keep their previous value (mask type 1)."""
        out = self.copy()
        last = np.zeros(N_FAPS, np.int64)
        for i in range(len(out)):
            m = out.mask[i]
            last = np.where(m, out.values[i], last)
            out.values[i] = last
        return out


@dataclass(frozen=True)
class RangeIssue:
    frame: int  # index into the sequence
    frame_number: int  # number as stored
    field: str  # FAP name or high-level field
    value: int
    low: int
    high: int

    def __str__(self) -> str:
        return (
            f"frame {self.frame_number} (index {self.frame}): {self.field} = {self.value} "
            f"is outside the standard's range {self.low}..{self.high}"
        )


def validate(seq: FapSequence) -> list[RangeIssue]:
    """Flag (not clamp) sent values outside the standard's ranges, naming frame and field."""
    issues: list[RangeIssue] = []
    lows = np.array([f.min_value for f in FAPS])
    highs = np.array([f.max_value for f in FAPS])
    bad = seq.mask & ((seq.values < lows) | (seq.values > highs))
    bad[:, :2] = False
    for fr, i in zip(*np.nonzero(bad)):
        issues.append(
            RangeIssue(
                int(fr), int(seq.frame_numbers[fr]), FAPS[i].name, int(seq.values[fr, i]), int(lows[i]), int(highs[i])
            )
        )
    hl_limits = [
        (0, "viseme", VISEME_FIELDS, (N_VISEMES, N_VISEMES, MAX_BLEND, 1), seq.viseme),
        (
            1,
            "expression",
            EXPRESSION_FIELDS,
            (N_EXPRESSIONS, MAX_BLEND, N_EXPRESSIONS, MAX_BLEND, 1, 1),
            seq.expression,
        ),
    ]
    for col, prefix, names, highs_hl, arr in hl_limits:
        for fr in np.nonzero(seq.mask[:, col])[0]:
            for j, (name, hi) in enumerate(zip(names, highs_hl)):
                v = int(arr[fr, j])
                if not 0 <= v <= hi:
                    issues.append(RangeIssue(int(fr), int(seq.frame_numbers[fr]), f"{prefix}_{name}", v, 0, hi))
    issues.sort(key=lambda r: r.frame)
    return issues
