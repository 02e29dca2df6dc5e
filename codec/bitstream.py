"""MPEG-4 FBA bitstreams (FAPs, predictive mode): encode, decode, describe, statistics.

Stream layout (spec 5.1-5.8): ``0x000001BA`` at offset 0, then one plane per coded frame (optionally preceded, at
I-planes, by ``next_start_code()`` + ``0x000001BB``), then ``next_start_code()`` + ``0x000001B1``. The plane syntax
is in codec.bitstream_syntax, the arithmetic coder in codec.arith, the encoder's policies in codec.encoder.

The DCT mode's seams:
* ``encode(..., mode="dct")`` calls ``codec.dct.stream.encode``; ``mode="auto"`` calls ``codec.dct.auto.choose``
  (fewer bits at the same error bound).
* ``decode`` meets an I-plane whose ``fba_object_coding_type`` is 1 after reading its plane header and mask
  section; it then calls ``codec.dct.stream.decode_segment_planes(reader, header, params, state, frame_number)``
  (``params`` None for the P-planes that follow), which returns ``DecodedFrame`` objects and leaves the reader
  after the segment (codec.decoder).
* Both reuse codec.bitstream_syntax (plane header, mask section, viseme/expression coding, CoderState).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np

from codec.bitstream_syntax import (
    DCT,
)
from codec.dct import stream as dct
from codec.dct.auto import choose
from codec.decoder import DecodeResult, PlaneInfo, ResyncEvent, decode, decode_file, decode_full, fill_skipped
from codec.encoder import encode_predictive
from codec.errors import BitstreamError, EncodeError
from codec.faps import GROUPS
from codec.sequence import FapSequence

MODES = ("predictive", "dct", "auto")


# --- encoding ----------------------------------------------------------------------------------------------------
def encode(seq: FapSequence, *, quant: int = 1, intra_period: int | None = None, start_codes: bool = False,
           policy: str = "default", mode: str = "predictive") -> bytes:
    """Encode a FapSequence as an FBA bitstream. EncodeError for what the syntax cannot represent.

    ``intra_period`` None: 25 frames, except for the default policy without start codes (see codec.encoder).
    """
    if mode == "predictive":
        return encode_predictive(seq, quant=quant, intra_period=intra_period, start_codes=start_codes, policy=policy)
    if mode == "dct":
        return dct.encode(seq, quant=quant, intra_period=intra_period, start_codes=start_codes)
    if mode == "auto":
        return choose(seq, quant=quant, intra_period=intra_period, start_codes=start_codes, policy=policy).data
    raise EncodeError(f"unknown mode {mode!r} (choose from {', '.join(MODES)})")


def encode_file(seq: FapSequence, path: "str | os.PathLike[str]", **options) -> bytes:
    """Encode and write atomically; returns the bytes."""
    from codec.atomic import atomic_write  # noqa: PLC0415

    data = encode(seq, **options)
    atomic_write(path, data)
    return data


# --- decoding: codec.decoder's API, public here too ------------------------------------------------------------
__all__ = ["DecodeResult", "MODES", "PlaneInfo", "ResyncEvent", "StreamStats", "decode", "decode_file", "decode_full",
           "describe_stream", "encode", "encode_file", "fill_skipped", "stream_stats"]  # fmt: skip


# --- statistics --------------------------------------------------------------------------------------------------
@dataclass
class StreamStats:
    frames: int  # decoded frames, skipped ones included (= len(decode(data)))
    planes: int  # coded planes
    fps: Fraction
    mode: str
    quant: list[int]  # distinct fap_quant values, in order of appearance
    i_planes: int
    p_planes: int
    skipped_frames: int
    total_bits: int
    bits_per_frame: np.ndarray  # per decoded frame, header included; 0 for a skipped frame
    group_bits: np.ndarray  # 10 groups, float (arithmetic segments shared out by symbol information)
    other_bits: float  # start/end codes, headers, masks, ranges
    mask_types: list[list[int]]
    notes: list[str] = field(default_factory=list)  # decoder notes and, for DCT streams, codec.dct.stream's lines

    @property
    def seconds(self) -> float:
        return float(self.frames / self.fps) if self.frames else 0.0

    @property
    def kbit_per_s(self) -> float:
        return self.total_bits / self.seconds / 1000.0 if self.seconds else 0.0

    @property
    def mean_bits_per_frame(self) -> float:
        return self.total_bits / self.frames if self.frames else 0.0


def stream_stats(data: bytes) -> StreamStats:
    """Frames, rate, mode, quantiser, I/P counts, bits per frame and per FAP group, kbit/s."""
    res = decode_full(data, collect=True)
    seq = res.sequence
    planes = res.planes
    group = np.zeros(10)
    for p in planes:
        group += np.asarray(p.group_bits)
    quants: list[int] = []
    for q in res.quants:
        if q not in quants:
            quants.append(q)
    mode = "dct" if res.coding_types and all(c == DCT for c in res.coding_types) else (
        "mixed" if DCT in res.coding_types else "predictive")
    coded = [p for p in planes if not p.skipped]
    return StreamStats(
        frames=len(seq), planes=len(coded), fps=seq.fps, mode=mode, quant=quants,
        i_planes=sum(p.intra for p in coded), p_planes=sum(not p.intra for p in coded),
        skipped_frames=len(planes) - len(coded), total_bits=len(data) * 8,
        bits_per_frame=np.array([p.bits for p in planes], dtype=np.int64), group_bits=group,
        other_bits=len(data) * 8 - float(group.sum()), mask_types=res.mask_types,
        notes=res.dct_lines + res.notes,
    )


_MASK_TYPE_NAMES = {0: "none", 1: "keep", 2: "interpolate", 3: "all"}


def describe_stream(path: "str | os.PathLike[str]", data: bytes | None = None) -> list[str]:
    """`fba info` lines for an .fba file (``data``: its bytes, already read, e.g. from stdin)."""
    data = Path(path).read_bytes() if data is None else data
    try:
        s = stream_stats(data)
    except BitstreamError as e:
        raise BitstreamError(f"{e.detail} (in {path})", bit=e.bit, frame=e.frame, field=e.field) from None
    out = [
        f"file:        {Path(path).name} ({len(data)} bytes, FBA bitstream, {s.mode} mode)",
        f"frames:      {s.frames}" + (f" ({s.planes} planes, {s.skipped_frames} skipped)" if s.skipped_frames
                                      else ""),
        f"frame rate:  {float(s.fps):g} fps" + (f" ({s.fps})" if s.fps.denominator != 1 else ""),
        f"duration:    {s.seconds:.3f} s",
        f"planes:      {s.i_planes} I, {s.p_planes} P",
        f"fap_quant:   {', '.join(map(str, s.quant)) or '-'}",
        f"total bits:  {s.total_bits}  ({s.mean_bits_per_frame:.1f} bits/frame, {s.kbit_per_s:.2f} kbit/s)",
    ]
    if len(s.bits_per_frame):
        b = s.bits_per_frame
        out.append(f"bits/plane:  min {b.min()}  mean {b.mean():.1f}  max {b.max()}")
    distinct: list[list[int]] = []
    for m in s.mask_types:
        if m not in distinct:
            distinct.append(m)
    out.append("per group (mask types of the I-planes; bits):")
    for g in GROUPS:
        types = "/".join(sorted({_MASK_TYPE_NAMES[m[g.number - 1]] for m in distinct})) or "-"
        out.append(f"  group {g.number:2d} {g.title:48s} {types:18s} {s.group_bits[g.number - 1]:10.0f} bits")
    label = "headers, masks, ranges, start codes" + (" (and DCT segments)" if s.mode != "predictive" else "")
    out.append(f"  {label:70s}{s.other_bits:10.0f} bits")
    out.extend(s.notes)
    return out
