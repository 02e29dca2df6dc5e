"""Decoding FBA bitstreams: the plane loop of both modes (DCT segments through codec.dct.stream), resync at
start codes, and the FapSequence the frames make.

Why apart from codec.bitstream: the DCT mode's `--mode auto` decodes to compare candidates, and codec.bitstream
dispatches encoding to it; with the decoder here, the imports run one way (bitstream -> dct.auto -> decoder).
"""

from __future__ import annotations

import math
import os
from array import array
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
    """One loss and its recovery: where the error was found, where decoding resumed, the frames lost."""

    error: str  # the BitstreamError's message
    bit: int  # where the error was detected
    resumed_at: int | None  # bit offset of the plane start code decoding resumed at, None if none followed
    planes_before: int  # frames decoded before the error
    searched_from: int = 32  # the end of the last good plane: the search for a start code began there
    last_frame: int = -1  # the number of the last frame decoded before the loss (-1: none)
    resumed_frame: int | None = None  # the number of the first frame decoded after it
    placed_by: str = ""  # "time code" (the frames after keep their place in time) or "count" (position unknown)

    @property
    def frames_lost(self) -> int | None:
        """Frames between the last good one and the first recovered one; None when the count is unknown."""
        if self.resumed_frame is None or self.placed_by != "time code":
            return None
        return self.resumed_frame - self.last_frame - 1

    def __str__(self) -> str:
        head = f"after frame {self.last_frame} (plane {self.planes_before}): {self.error}; "
        if self.resumed_at is None:
            return head + "no later I-plane start code: the rest of the stream is lost"
        skipped = (self.resumed_at - self.searched_from) // 8
        head += f"resumed at bit {self.resumed_at} (byte {self.resumed_at // 8}), {skipped} bytes skipped"
        if self.resumed_frame is None:
            return head
        lost = self.frames_lost
        if lost is None:
            return head + (f"; the I-plane carries no time code: an unknown number of frames lost, later frames "
                           f"numbered on from {self.resumed_frame} (they may play early)")
        span = f"frames {self.last_frame + 1}..{self.resumed_frame - 1}" if lost else "no frame"
        return head + f"; {lost} frames lost ({span}), placed by the I-plane's time code"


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

    @property
    def frames_lost(self) -> int:
        """Frames known lost to errors (resync events placed by a time code)."""
        return sum(e.frames_lost or 0 for e in self.events)


class _Frames:
    """The decoded frames, compact: flat int64 arrays of the masked values and one (mask, interpolate) entry per
    I-plane, not a Python object per frame, so memory stays proportional to what was coded (a run of empty planes
    costs 88 bytes a frame) on long or hostile streams."""

    def __init__(self) -> None:
        self.values = array("q")  # the masked FAPs 3..68 of each frame, in FAP order
        self.vis = array("q")  # 4 per frame
        self.exp = array("q")  # 6 per frame
        self.numbers = array("q")
        self.mask_ids = array("q")
        self.masks: list[tuple[list[bool], list[bool]]] = []
        self.cols: list[list[int]] = []  # per mask: the indices of its masked FAPs 3..68
        self.n = 0

    def set_mask(self, mask: list[bool], interp: list[bool]) -> None:
        if not self.masks or self.masks[-1][0] is not mask or self.masks[-1][1] is not interp:
            self.masks.append((mask, interp))
            self.cols.append([i for i in range(2, N_FAPS) if mask[i]])

    def add(self, values: list[int], vis: list[int], exp: list[int], number: int) -> None:
        self.values.extend([values[i] for i in self.cols[-1]])
        self.vis.extend(vis)
        self.exp.extend(exp)
        self.numbers.append(number)
        self.mask_ids.append(len(self.masks) - 1)
        self.n += 1


class _Decoder:
    def __init__(self, data: bytes, *, collect: bool = False, max_frames: int = MAX_FRAMES):
        self.r = BitReader(data)
        self.st = CoderState()
        self.out = _Frames()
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
        self.good_end = 32  # bit after the last plane decoded without error: resync searches from here
        self.intra_frames: list[int] = []  # frame numbers of the I-planes decoded after a start code
        self.marked = False  # the plane being decoded follows a plane start code
        self.tc_origin: tuple[int, int] | None = None  # (seconds, frame number) of the first time code seen
        self.pending: ResyncEvent | None = None  # the loss whose first recovered frame is not known yet

    def plane(self) -> None:
        r, st = self.r, self.st
        start = r.pos
        r.frame = self.out.n
        h = read_plane_header(r, self.max_frames - 1 - self.frame_number)
        gbits = [0.0] * 10 if self.collect else None
        if h.is_intra:
            if h.frame_rate is not None:
                rate = fields_frame_rate(h.frame_rate)
                if self.fps is None:
                    self.fps = rate
                elif rate != self.fps:
                    self.result_notes.append(
                        f"plane {self.out.n}: frame rate changes to {rate} (kept {self.fps})")
            p = read_mask_section(r)
            self._place(h)
            if gbits is not None:
                self.quants.append(p.fap_quant)
                self.mask_types.append(list(p.mask_types))
                self.coding_types.append(p.coding_type)
            if p.coding_type == DCT:
                self._dct(h, p, start)
                return
            codes = read_new_minmax(r, p.mask)  # what no I-plane has sent keeps the spec 5.4 defaults
            st.begin_intra(p, codes)
            self.interp = [False] * N_FAPS
            for g in range(10):
                if p.mask_types[g] == MASK_INTERPOLATE:
                    for i in range(GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]):
                        self.interp[i] = not p.mask[i]
            self.out.set_mask(st.mask, self.interp)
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
        self._check_limit(self.frame_number)
        if intra and self.marked:
            self.intra_frames.append(self.frame_number)
        self.out.add(pred, vis, exp, self.frame_number)
        self._recovered()
        if gbits is not None:
            seg_bits = r.pos - seg_at
            total_info = sum(costs) or 1.0
            for k, c in zip(st.faps, costs):
                gbits[_group_of(k)] += c * seg_bits / total_info if costs else 0.0
            gbits[0] += hl_bits
            total = r.pos - start
            self._skipped_slots(start, h.skip)
            self.planes.append(PlaneInfo(start, total, intra, h.skip, gbits, total - sum(gbits)))

    def _check_limit(self, number: int) -> None:
        if number >= self.max_frames:
            raise self.r.error(f"frame number {number}: the stream holds more frames than the limit of "
                               f"{self.max_frames} (MAX_FRAMES, see docs/codec.md)", "fba_object_plane")

    def _place(self, h: PlaneHeader) -> None:
        """An I-plane's time code fixes its place in time after a loss (spec 5.3: PTS = the time code's
        seconds); the first time code seen is the origin. Elsewhere it is only checked for consistency."""
        if h.time_code is None:
            return
        hh, mm, ss = h.time_code
        seconds = 3600 * hh + 60 * mm + ss
        if self.tc_origin is None:
            self.tc_origin = (seconds, self.frame_number + h.skip + 1)
            return
        if self.pending is None or self.pending.resumed_frame is not None:
            return
        fps = self.fps or DEFAULT_FPS
        o_sec, o_frame = self.tc_origin
        if math.floor(o_frame / fps) == o_sec:  # codec.encoder's absolute floor(frame / fps)
            o_frame = 0
        else:  # some other origin: count from the first time code
            seconds -= o_sec
        lo = o_frame + math.ceil(seconds * fps)  # first and last frame of that second
        hi = o_frame + math.ceil((seconds + 1) * fps) - 1
        after = self.frame_number + h.skip + 1  # where counting on would put it: no earlier than that
        lo = max(lo, after)
        if hi < lo:
            return
        # a time code has whole seconds: within that second, the frame the skipped bytes suggest (at the mean
        # bits per frame so far), among the frames of the I-planes' rhythm when they came regularly
        ev = self.pending
        per_frame = (ev.searched_from - 32) / max(1, self.out.n)
        estimate = after + round((ev.resumed_at - ev.searched_from) / per_frame) if per_frame else after
        candidates = range(lo, hi + 1)
        period = _common_gap(self.intra_frames)
        if period:
            base = self.intra_frames[0]
            rhythm = range(base + -(-(lo - base) // period) * period, hi + 1, period)
            candidates = rhythm or candidates
        guess = min(candidates, key=lambda c: abs(c - estimate))
        self.frame_number = guess - h.skip - 1
        self.pending.placed_by = "time code"

    def _recovered(self) -> None:
        if self.pending is not None and self.pending.resumed_frame is None:
            self.pending.resumed_frame = self.frame_number
            if not self.pending.placed_by:
                self.pending.placed_by = "count"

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
        if frames:
            self._check_limit(frames[-1].frame_number)
        if frames and h.is_intra and self.marked:
            self.intra_frames.append(frames[0].frame_number)
        for f in frames:
            self.frame_number = f.frame_number
            self.out.set_mask(f.mask, f.interpolate)
            self.out.add(f.values, f.viseme, f.expression, f.frame_number)
            self._recovered()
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
            step_at = r.pos
            try:
                if self._step():
                    break
                self.good_end = r.pos
            except BitstreamError as e:
                if not resync:
                    raise
                at = e.bit if e.bit is not None else r.pos
                # from the end of the last good plane, but past a start code the failed step began with
                nxt = self._next_intra_start_code(self.good_end, not_at=step_at)
                ev = ResyncEvent(str(e), at, nxt, self.out.n, self.good_end,
                                 int(self.out.numbers[-1]) if self.out.n else -1)
                events.append(ev)
                if self.marked and self.intra_frames:  # the failed plane followed a start code: the I-plane
                    self.intra_frames.append(ev.last_frame + 1)  # of the rhythm at the next frame (skip 0)
                if nxt is None:
                    break
                self.pending = ev
                r.pos = nxt
                self.good_end = nxt
                self.resuming = True
                self.st = CoderState(codes=[list(c) for c in self.st.codes])
        return events

    def _step(self) -> bool:
        """Decode what comes next; True at the end code."""
        r = self.r
        r.frame = self.out.n
        code = r.start_code_next()
        self.marked = code == FBA_OBJECT_PLANE_START_CODE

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

    def _next_intra_start_code(self, from_bit: int, not_at: int) -> int | None:
        """The first plane start code followed by an I-plane at or after ``from_bit``, other than one whose
        stuffing or code begins at ``not_at`` (the step that failed began with it: retrying it would fail again)."""
        r = self.r
        bit = from_bit
        while True:
            found = r.find_start_code(FBA_OBJECT_PLANE_START_CODE, bit)
            if found is None:
                return None
            if r.nextbits_at(found + 32, 1) == 1 and not not_at <= found < not_at + 40:
                # position before the start code's stuffing is unknown; start at the code itself (bare, aligned)
                return found
            bit = found + 8

    def sequence(self) -> FapSequence:
        o = self.out
        n = o.n
        seq = FapSequence.empty(0, self.fps or DEFAULT_FPS)
        if n:
            ids = np.frombuffer(o.mask_ids, dtype=np.int64)
            masks = np.array([m for m, _ in o.masks], dtype=bool).reshape(-1, N_FAPS)
            interps = np.array([i for _, i in o.masks], dtype=bool).reshape(-1, N_FAPS)
            values = np.zeros((n, N_FAPS), np.int64)  # unsent FAPs read 0 (the mask says they were not sent)
            flat = np.frombuffer(o.values, dtype=np.int64)
            bounds = [0, *(np.flatnonzero(np.diff(ids)) + 1).tolist(), n]
            at = 0
            for a, b in zip(bounds, bounds[1:]):  # runs of frames under one mask
                cols = o.cols[ids[a]]
                k = (b - a) * len(cols)
                if cols:
                    values[a:b, cols] = flat[at:at + k].reshape(b - a, len(cols))
                at += k
            seq = FapSequence(values, masks[ids], np.frombuffer(o.vis, dtype=np.int64).reshape(n, 4),
                              np.frombuffer(o.exp, dtype=np.int64).reshape(n, 6), self.fps or DEFAULT_FPS,
                              np.frombuffer(o.numbers, dtype=np.int64), interps[ids])
        seq.name = "decoded"
        return seq


def _common_gap(frames: list[int]) -> int | None:
    """The spacing of regularly placed I-planes (the most common gap, if it is most of them), else None."""
    gaps = [b - a for a, b in zip(frames, frames[1:])]
    if not gaps:
        return None
    best = max(set(gaps), key=gaps.count)
    return best if gaps.count(best) * 2 > len(gaps) else None


def _group_of(fap_index: int) -> int:
    for g in range(10):
        if fap_index < GROUP_BOUNDS[g + 1]:
            return g
    raise ValueError(fap_index)


def decode_full(data: bytes, *, resync: bool = False, collect: bool = False,
                fill_skipped: bool = True, max_frames: int = MAX_FRAMES) -> DecodeResult:
    """Decode with everything the decoder learnt: resync events, notes and (with ``collect``) per-plane bits.

    ``fill_skipped``: one frame per frame period, skipped frames holding the frame before them (what a player
    shows); False: one frame per plane, the skips visible as gaps in ``frame_numbers``. ``max_frames``: frame
    numbers beyond are refused (at most MAX_FRAMES; lower it to bound the work on untrusted input further).
    """
    d = _Decoder(data, collect=collect, max_frames=min(max_frames, MAX_FRAMES))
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
