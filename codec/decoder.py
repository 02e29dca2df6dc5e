"""Decoding FBA bitstreams: the plane loop of both modes (DCT segments through codec.dct.stream), resync at
start codes, and the FapSequence the frames make.

Why apart from codec.bitstream: the DCT mode's `--mode auto` decodes to compare candidates, and codec.bitstream
dispatches encoding to it; with the decoder here, the imports run one way (bitstream -> dct.auto -> decoder).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

import numpy as np

from codec.arith import decode_segment
from codec.bitio import FBA_OBJECT_PLANE_START_CODE, FBA_OBJECT_START_CODE, VISUAL_OBJECT_SEQUENCE_END_CODE, BitReader
from codec.bitstream_syntax import (
    DCT,
    GROUP_BOUNDS,
    MASK_INTERPOLATE,
    MAX_FRAMES,
    CoderState,
    DecodedFrame,
    IntraParams,
    PlaneHeader,
    fields_frame_rate,
    read_high_level,
    read_mask_section,
    read_new_minmax,
    read_plane_header,
)
from codec.errors import BitstreamError
from codec.faps import N_FAPS
from codec.sequence import FapSequence

DEFAULT_FPS = Fraction(25)  # when no I-plane carries a frame rate (the .fap default; visage's encoder default)


@dataclass
class PlaneInfo:
    """What stream_stats and describe_stream report per decoded frame: a plane, or a skipped frame (0 bits), so
    that the list lines up with decode()'s frames."""

    bit: int
    bits: int
    intra: bool
    skip: int
    group_bits: list[float]  # 10 groups; the header/mask/range fields not tied to a group are in `other_bits`
    other_bits: float
    skipped: bool = False  # a frame not coded (held from the frame before it)


@dataclass
class ResyncEvent:
    error: str  # the BitstreamError's message
    bit: int  # where the error was detected
    resumed_at: int | None  # bit offset of the plane start code decoding resumed at, None if none followed
    planes_before: int  # planes decoded before the error

    def __str__(self) -> str:
        where = f"resumed at bit {self.resumed_at} (byte {self.resumed_at // 8})" if self.resumed_at is not None \
            else "no later I-plane start code: the rest of the stream is lost"
        skipped = "" if self.resumed_at is None else f", {(self.resumed_at - self.bit) // 8} bytes skipped"
        return f"after plane {self.planes_before}: {self.error}; {where}{skipped}"


@dataclass
class DecodeResult:
    sequence: FapSequence
    events: list[ResyncEvent] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    planes: list[PlaneInfo] = field(default_factory=list)
    quants: list[int] = field(default_factory=list)  # fap_quant of each I-plane
    mask_types: list[list[int]] = field(default_factory=list)  # per I-plane
    coding_types: list[int] = field(default_factory=list)
    dct_lines: list[str] = field(default_factory=list)  # codec.dct.stream's own `fba info` lines, for DCT streams


class _Decoder:
    def __init__(self, data: bytes, *, collect: bool = False, max_frames: int = MAX_FRAMES):
        self.r = BitReader(data)
        self.st = CoderState()
        self.frames: list[DecodedFrame] = []
        self.collect = collect
        self.max_frames = max_frames
        self.fps: Fraction | None = None
        self.frame_number = -1
        self.result_notes: list[str] = []
        self.planes: list[PlaneInfo] = []
        self.quants: list[int] = []
        self.mask_types: list[list[int]] = []
        self.coding_types: list[int] = []
        self.interp: list[bool] = [False] * N_FAPS
        self.resuming = False  # just repositioned at a bare plane start code by resync

    def plane(self) -> None:
        r, st = self.r, self.st
        start = r.pos
        r.frame = len(self.frames)
        h = read_plane_header(r, self.max_frames)
        gbits = [0.0] * 10 if self.collect else None
        if h.is_intra:
            if h.frame_rate is not None:
                rate = fields_frame_rate(h.frame_rate)
                if self.fps is None:
                    self.fps = rate
                elif rate != self.fps:
                    self.result_notes.append(
                        f"plane {len(self.frames)}: frame rate changes to {rate} (kept {self.fps})")
            p = read_mask_section(r)
            if gbits is not None:
                self.quants.append(p.fap_quant)
                self.mask_types.append(list(p.mask_types))
                self.coding_types.append(p.coding_type)
            if p.coding_type == DCT:
                self._dct(h, p, start)
                return
            codes = read_new_minmax(r, p.mask)  # what the first I-plane does not send keeps the spec 5.4 defaults
            st.begin_intra(p, codes)
            self.interp = [False] * N_FAPS
            for g in range(10):
                if p.mask_types[g] == MASK_INTERPOLATE:
                    for i in range(GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]):
                        self.interp[i] = not p.mask[i]
        else:
            if not st.have_intra:
                raise r.error("P-plane before any I-plane", "is_intra", start)
            if st.coding_type == DCT:
                self._dct(h, None, start)
                return
        intra = h.is_intra
        vis = [0, 0, 0, 0]
        exp = [0, 0, 0, 0, 0, 0]
        seg_start = r.pos
        if st.mask[0]:
            v, f = read_high_level(r, st, "viseme", intra)
            vis = v + f
        if st.mask[1]:
            e, f = read_high_level(r, st, "expression", intra)
            exp = [e[0], e[1], e[2], e[3], f[0], f[1]]
        hl_bits = r.pos - seg_start
        costs: list[float] | None = [] if gbits is not None else None
        seg_at = r.pos
        pred = st.pred
        if intra:
            syms = decode_segment(r, st.intra_models, False, "I-FAPs", costs)
            for k, s, mn, step in zip(st.faps, syms, st.i_min, st.steps):
                pred[k] = (s + mn) * step
        else:
            syms = decode_segment(r, st.inter_models, True, "P-FAPs", costs)
            for k, s, mn, step in zip(st.faps, syms, st.p_min, st.steps):
                pred[k] += (s + mn) * step
        self.frame_number += h.skip + 1
        if self.frame_number >= self.max_frames:
            raise r.error(f"frame number {self.frame_number} beyond this decoder's limit of {self.max_frames} "
                          "frames (hostile skip counts?)", "number_of_frames_to_skip")
        self.frames.append(DecodedFrame(list(pred), st.mask, self.interp, vis, exp, self.frame_number))
        if gbits is not None:
            seg_bits = r.pos - seg_at
            total_info = sum(costs) or 1.0
            for k, c in zip(st.faps, costs):
                gbits[_group_of(k)] += c * seg_bits / total_info if costs else 0.0
            gbits[0] += hl_bits
            total = r.pos - start
            self._skipped_slots(start, h.skip)
            self.planes.append(PlaneInfo(start, total, intra, h.skip, gbits, total - sum(gbits)))

    def _skipped_slots(self, bit: int, skip: int) -> None:
        """Zero-bit entries for the frames skipped before a plane (not before the first: decode starts there)."""
        if self.planes:
            for _ in range(skip):
                self.planes.append(PlaneInfo(bit, 0, False, 0, [0.0] * 10, 0.0, True))

    def _dct(self, h: PlaneHeader, p: IntraParams | None, start: int) -> None:
        """The seam to codec.dct.stream (see the module docstring): a whole segment of planes."""
        try:
            from codec.dct.stream import decode_segment_planes  # noqa: PLC0415
        except ImportError:
            raise self.r.error("coding_type 1 (DCT) not supported", "fba_object_coding_type") from None
        frames = decode_segment_planes(self.r, h, p, self.st, self.frame_number)
        if frames and frames[-1].frame_number >= self.max_frames:
            raise self.r.error(f"frame number beyond this decoder's limit of {self.max_frames} frames",
                               "number_of_frames_to_skip")
        for f in frames:
            self.frame_number = f.frame_number
            self.frames.append(f)
        if self.collect and frames:
            bits = self.r.pos - start  # a segment's bits, shared out evenly over its frames (no per-group split)
            self._skipped_slots(start, h.skip)
            for k in range(len(frames)):
                share = bits // len(frames) + (k < bits % len(frames))
                self.planes.append(PlaneInfo(start, share, h.is_intra and k == 0, h.skip if k == 0 else 0,
                                             [0.0] * 10, float(share)))

    def run(self, resync: bool) -> list[ResyncEvent]:
        r = self.r
        events: list[ResyncEvent] = []
        if r.nbits < 32 or r.peek(32) != FBA_OBJECT_START_CODE:
            raise BitstreamError("not an FBA stream: it does not start with fba_object_start_code 0x000001BA",
                                 bit=0, field="fba_object_start_code")
        r.pos = 32
        while True:
            try:
                if self._step():
                    break
            except BitstreamError as e:
                if not resync:
                    raise
                at = e.bit if e.bit is not None else r.pos
                nxt = self._next_intra_start_code(max(at - 32, 32))
                events.append(ResyncEvent(str(e), at, nxt, len(self.frames)))
                if nxt is None:
                    break
                r.pos = nxt
                self.resuming = True
                self.st = CoderState(codes=[list(c) for c in self.st.codes])
        return events

    def _step(self) -> bool:
        """Decode what comes next; True at the end code."""
        r = self.r
        r.frame = len(self.frames)
        code = r.start_code_next()

        if code is not None:
            bare = r.next_start_code(lenient=True, field="next_start_code") is False
            if bare and not self.resuming:
                self.result_notes.append(f"bit {r.pos}: start code 0x{code:08X} without next_start_code() stuffing "
                                         "(accepted)")
            self.resuming = False
            r.read(32, "start_code")
            if code == VISUAL_OBJECT_SEQUENCE_END_CODE:
                rest = r.data[r.pos >> 3:]
                if rest.strip(b"\x00"):  # an end code in the middle of data: corruption, not padding
                    raise r.error(f"{len(rest)} bytes of data after visual_object_sequence_end_code",
                                  "visual_object_sequence_end_code", r.pos - 32)
                if rest:
                    self.result_notes.append(f"{len(rest)} zero bytes after the end code ignored")
                return True
            if code != FBA_OBJECT_PLANE_START_CODE:
                raise r.error(f"unexpected start code 0x{code:08X}", "start_code", r.pos - 32)
        if r.bits_left == 0:
            raise r.error("stream ends without visual_object_sequence_end_code 0x000001B1 (truncated?)",
                          "visual_object_sequence_end_code")
        self.plane()
        return False

    def _next_intra_start_code(self, from_bit: int) -> int | None:
        r = self.r
        bit = from_bit
        while True:
            found = r.find_start_code(FBA_OBJECT_PLANE_START_CODE, bit)
            if found is None:
                return None
            nxt = r.nextbits_at(found + 32, 1)
            if nxt == 1:
                # position before the start code's stuffing is unknown; start at the code itself (bare, aligned)
                return found
            bit = found + 8

    def sequence(self) -> FapSequence:
        n = len(self.frames)
        seq = FapSequence.empty(n, self.fps or DEFAULT_FPS)
        if n:
            seq.values = np.array([f.values for f in self.frames], dtype=np.int64)
            seq.mask = np.array([f.mask for f in self.frames], dtype=bool)
            seq.values[~seq.mask] = 0
            seq.interpolate = np.array([f.interpolate for f in self.frames], dtype=bool)
            seq.viseme = np.array([f.viseme for f in self.frames], dtype=np.int64)
            seq.expression = np.array([f.expression for f in self.frames], dtype=np.int64)
            seq.frame_numbers = np.array([f.frame_number for f in self.frames], dtype=np.int64)
        seq.name = "decoded"
        return seq


def _group_of(fap_index: int) -> int:
    for g in range(10):
        if fap_index < GROUP_BOUNDS[g + 1]:
            return g
    raise ValueError(fap_index)


def decode_full(data: bytes, *, resync: bool = False, collect: bool = False,
                fill_skipped: bool = True) -> DecodeResult:
    """Decode with everything the decoder learnt: resync events, notes and (with ``collect``) per-plane bits.

    ``fill_skipped``: one frame per frame period, skipped frames holding the frame before them (what a player
    shows); False: one frame per plane, the skips visible as gaps in ``frame_numbers``.
    """
    d = _Decoder(data, collect=collect)
    events = d.run(resync)
    seq = d.sequence()
    if fill_skipped:
        seq = _fill(seq)
    for e in events:
        seq.comments.append(f"resync: {e}")
    seq.comments.extend(d.result_notes)
    dct_lines: list[str] = []
    if collect and DCT in d.coding_types:
        from codec.dct.stream import dct_state_of, describe  # noqa: PLC0415

        dct_lines = describe(dct_state_of(d.st), len(data) * 8)
    return DecodeResult(seq, events, d.result_notes, d.planes, d.quants, d.mask_types, d.coding_types, dct_lines)


def decode(data: bytes, *, resync: bool = False, fill_skipped: bool = True) -> FapSequence:
    """Decode an FBA stream into one frame per frame period (skipped frames hold the previous frame).

    Any truncated, corrupt or hostile input raises BitstreamError naming the bit offset, frame and field. With
    ``resync``, errors skip to the next I-plane start code and are reported in the sequence's comments.
    ``fill_skipped=False`` gives one frame per plane instead, with the skips as gaps in ``frame_numbers``.
    """
    return decode_full(data, resync=resync, fill_skipped=fill_skipped).sequence


def decode_file(path: "str | os.PathLike[str]", *, resync: bool = False, fill_skipped: bool = True) -> FapSequence:
    data = Path(path).read_bytes()
    try:
        seq = decode(data, resync=resync, fill_skipped=fill_skipped)
    except BitstreamError as e:
        raise BitstreamError(f"{e.detail} (in {path})", bit=e.bit, frame=e.frame, field=e.field) from None
    seq.name = Path(path).name
    return seq


def fill_skipped(seq: FapSequence) -> FapSequence:
    """One frame per frame number from the first to the last: skipped frames repeat the frame before them."""
    return _fill(seq)


def _fill(seq: FapSequence) -> FapSequence:
    if not len(seq):
        return seq.copy()
    fns = seq.frame_numbers
    idx = np.searchsorted(fns, np.arange(fns[0], fns[-1] + 1), side="right") - 1
    out = FapSequence(seq.values[idx], seq.mask[idx], seq.viseme[idx], seq.expression[idx], seq.fps,
                      np.arange(fns[0], fns[-1] + 1), seq.interpolate[idx], seq.name, list(seq.comments))
    return out
