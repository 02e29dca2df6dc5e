"""What the save-as-bitstream dialog and the stream info panel show, computed without Qt.

Why apart: "what would this stream cost and how far off would it be" is answered once, here, for the
dialog, the tests and scripts alike. The codec does the coding (``codec.bitstream``); this module only
encodes, decodes back and compares with the unquantised sequence, as a decoder would see both
(unsent FAPs hold their previous value).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from codec.faps import GROUPS, QP
from codec.sequence import FapSequence

MODES = ("predictive", "dct", "auto")


def bitstream_module():
    """``codec.bitstream``, or ImportError with a message saying which part is missing."""
    try:
        return importlib.import_module("codec.bitstream")
    except ImportError as e:
        raise ImportError(f"the FBA bitstream codec (codec.bitstream) is not available: {e}") from None


def have_bitstream() -> bool:
    try:
        bitstream_module()
    except ImportError:
        return False
    return True


@dataclass(frozen=True)
class EncodeOptions:
    mode: str = "predictive"
    quant: int = 1  # fap_quant 0..31 (0: unquantised)
    intra_period: int | None = 25  # an I-plane at least every this many frames; None: the codec's choice
    start_codes: bool = False  # a plane start code before every plane

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"coding mode {self.mode!r} is not one of {', '.join(MODES)}")
        if not 0 <= self.quant <= 31:
            raise ValueError(f"fap_quant must be 0..31, got {self.quant}")
        if self.intra_period is not None and self.intra_period < 1:
            raise ValueError(f"intra period must be at least 1 frame, got {self.intra_period}")

    def kwargs(self) -> dict[str, Any]:
        return {"quant": self.quant, "intra_period": self.intra_period, "start_codes": self.start_codes,
                "mode": self.mode}


@dataclass(frozen=True)
class EncodePreview:
    options: EncodeOptions
    data: bytes
    decoded: FapSequence
    n_bytes: int
    kbps: float
    max_error: float  # FAPU, over transmitted low-level FAPs, against the unquantised sequence
    rms_error: float
    worst: str  # "FAP 3 open_jaw at frame 12", or "" when exact
    bound: np.ndarray  # (68,) half a quantiser step per FAP: the most a straight quantiser may be off

    def summary(self) -> str:
        return (
            f"{self.n_bytes} bytes, {self.kbps:.2f} kbit/s, max error {self.max_error:g} FAPU, "
            f"RMS error {self.rms_error:.3f} FAPU"
        )


def quantiser_bound(quant: int) -> np.ndarray:
    """Half the quantiser step of each FAP (QP x fap_quant / 2; fap_quant 0 codes exactly)."""
    return QP * max(quant, 0) / 2.0


def compare(reference: FapSequence, decoded: FapSequence) -> tuple[float, float, str]:
    """Max and RMS difference of the low-level FAPs the reference transmits (held as a decoder holds)."""
    if len(reference) != len(decoded):
        raise ValueError(f"the decoded stream has {len(decoded)} frames, the sequence {len(reference)}")
    ref = reference.held().values.astype(np.float64)
    dec = decoded.held().values.astype(np.float64)
    active = reference.mask.any(axis=0)
    active[:2] = False
    if not active.any() or not len(reference):
        return 0.0, 0.0, ""
    diff = np.abs(ref - dec)[:, active]
    mx = float(diff.max())
    rms = float(np.sqrt(np.mean(diff**2)))
    worst = ""
    if mx > 0:
        fr, col = np.unravel_index(int(np.argmax(diff)), diff.shape)
        n = int(np.nonzero(active)[0][col]) + 1
        from codec.faps import FAPS  # noqa: PLC0415

        worst = f"FAP {n} {FAPS[n - 1].name} at frame {int(reference.frame_numbers[fr])}"
    return mx, rms, worst


def encode_preview(seq: FapSequence, options: EncodeOptions) -> EncodePreview:
    """Encode, decode back and measure; raises the codec's EncodeError (with its message) on failure."""
    bs = bitstream_module()
    data = bs.encode(seq, **options.kwargs())
    decoded = bs.decode(data)
    mx, rms, worst = compare(seq, decoded)
    seconds = seq.duration or (len(seq) / float(seq.fps))
    kbps = len(data) * 8 / 1000 / seconds if seconds else 0.0
    return EncodePreview(options, data, decoded, len(data), kbps, mx, rms, worst, quantiser_bound(options.quant))


@dataclass(frozen=True)
class StreamSummary:
    """The stream info panel's figures."""

    frames: int
    fps: float
    mode: str
    quant: str
    i_planes: int
    p_planes: int
    n_bytes: int
    kbps: float
    skipped: int  # frames the stream skips (they repeat the frame before)
    bits_per_frame: np.ndarray  # per decoded frame, header included (0 for a skipped frame)
    intra: np.ndarray  # per decoded frame: coded as an I-plane
    group_kbps: dict[str, float] = field(default_factory=dict)  # "2 jaw, chin, ..." -> kbit/s
    other_kbps: float = 0.0  # start codes, headers, masks, ranges

    def lines(self) -> list[str]:
        return [
            f"frames: {self.frames}",
            f"frame rate: {self.fps:g} fps",
            f"coding mode: {self.mode}",
            f"fap_quant: {self.quant}",
            f"I / P planes: {self.i_planes} / {self.p_planes}"
            + (f", {self.skipped} frame{'s' if self.skipped > 1 else ''} skipped" if self.skipped else ""),
            f"size: {self.n_bytes} bytes, {self.kbps:.2f} kbit/s",
        ]


def summarize(data: bytes) -> StreamSummary:
    """The panel's figures from the codec's ``stream_stats``; BitstreamError for a corrupt stream."""
    bs = bitstream_module()
    s = bs.stream_stats(data)
    planes = bs.decode_full(data, collect=True).planes
    seconds = s.seconds
    per_group = np.asarray(s.group_bits, dtype=np.float64) / seconds / 1000.0 if seconds else np.zeros(10)
    return StreamSummary(
        frames=int(s.frames),
        fps=float(s.fps),
        mode=str(s.mode),
        quant=", ".join(str(q) for q in s.quant),
        i_planes=int(s.i_planes),
        p_planes=int(s.p_planes),
        skipped=int(s.skipped_frames),
        n_bytes=len(data),
        kbps=float(s.kbit_per_s),
        bits_per_frame=np.asarray(s.bits_per_frame, dtype=np.float64),
        intra=np.array([bool(p.intra) and not getattr(p, "skipped", False) for p in planes], dtype=bool),
        group_kbps={f"{g.number} {g.title}": float(per_group[i]) for i, g in enumerate(GROUPS)},
        other_kbps=float(s.other_bits) / seconds / 1000.0 if seconds else 0.0,
    )
