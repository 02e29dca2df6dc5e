"""DCT (segment) coding mode: fba_object_coding_type 1, segments of 16 face object planes.

The mode of ISO/IEC 14496-2 that trades 16 frames of delay for fewer bits on smooth motion (spec 5.9, whose
content is UNVERIFIED recollection). Built to the known structure with this project's own tables
(codec.dct.tables): streams in this mode decode only with FBA Studio; predictive streams are the
interoperable ones. codec.bitstream writes and reads the plane headers and dispatches here for the segment
data; this module owns what follows the header of a segment's plane.

Segment data (after the plane header; an I-segment's header is an I-plane header with coding_type 1 and
fap_quant = an index into codec.dct.tables.FAP_SCALE; a P-segment's header is a P-plane header):

    dct_tables_id           4     I-segments only: which table set codes the stream (TABLES_STREAM_ID)
    segment_full            1     1: SEGMENT_LENGTH frames; 0: a short segment, the length follows
    segment_frames_minus1   4     only if segment_full == 0 (1..15 frames)
    group 1                       if FAP 1 or 2 is masked: per frame, codec.bitstream's predictive viseme and
                                  expression coding (frame 0 of an I-segment intra, the rest inter)
    for each masked FAP 3..68, in increasing order:
        block                     codec.dct.vlc: DC (intra, or difference to the previous segment's DC), AC
                                  run/level pairs, EOB

Error bounds (codec.dct.transform.error_bounds): per FAP and segment of n frames, with AC step
s = QP x FAP_SCALE[fap_quant], DC step 3s and the encoder's AC error a <= s (dead zone, tail dropping),
max |error| <= 3s/(2 sqrt n) + a P(n) + 0.5 with P(16) = 3.42, and RMS error <= sqrt((9s^2/4 + (n-1) a^2)/n) + 0.5;
fap_quant 0 is lossless.

Entry points codec.bitstream uses: ``encode(seq, quant=, intra_period=, start_codes=, policy=, mode=)`` for
modes "dct" and "auto" (auto: codec.dct.auto); ``decode_segment_planes(reader, header, params, state,
frame_number)`` for each coding_type-1 plane; ``dct_state_of(state)`` and ``describe(...)`` for ``fba info``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from codec.bitio import (
    FBA_OBJECT_PLANE_START_CODE,
    FBA_OBJECT_START_CODE,
    VISUAL_OBJECT_SEQUENCE_END_CODE,
    BitReader,
    BitWriter,
)
from codec.bitstream_syntax import (
    DCT,
    GROUP_BOUNDS,
    MASK_INTERPOLATE,
    CoderState,
    DecodedFrame,
    IntraParams,
    PlaneHeader,
    check_codable,
    expression_levels,
    frame_rate_fields,
    mask_types_for,
    read_high_level,
    viseme_levels,
    write_high_level,
    write_mask_section,
    write_plane_header,
)
from codec.dct.segments import Segment, plan, predict_dc
from codec.dct.tables import FAP_SCALE, SEGMENT_LENGTH, TABLES_ID, TABLES_STREAM_ID
from codec.dct.transform import reconstruct, steps
from codec.dct.vlc import read_block, write_block
from codec.errors import BitstreamError, EncodeError
from codec.faps import FAPS, QP
from codec.sequence import FapSequence

#: What ``fba info`` and the docs say about these streams (one sentence, one place).
NOT_NORMATIVE = (
    f"DCT mode uses {TABLES_ID}: the standard's tables are not public, so this stream decodes only with "
    "FBA Studio; predictive-mode streams are the interoperable ones"
)


@dataclass
class DctState:
    """What a decoder carries from segment to segment (each FAP's last DC level and segment length), and the
    statistics ``describe`` reports."""

    prev_dc: dict[int, tuple[int, int]] = field(default_factory=dict)
    i_segments: int = 0
    p_segments: int = 0
    short_segments: int = 0
    frames: int = 0
    group1_bits: int = 0
    block_bits: int = 0
    frame_number: int = -1
    interpolate: list[bool] = field(default_factory=lambda: [False] * 68)
    scale_index: int = 0  # the last I-segment's fap_quant: an index into FAP_SCALE
    group_bits: list[int] = field(default_factory=lambda: [0] * 10)  # bits per FAP group (group 1: viseme/expr.)


def group1_quant(scale_index: int) -> int:
    """The step of viseme_blend and expression_intensity inside segments (codec.bitstream_syntax.hl_step's
    argument): the FAP_SCALE value rounded down, at least 1; 0 (unquantised) at index 0. The plane header's
    fap_quant is a FAP_SCALE index in this mode, so it cannot be the blend step itself."""
    return 0 if scale_index == 0 else max(1, int(FAP_SCALE[scale_index]))


def begin_i_segment(st: CoderState, params: IntraParams) -> None:
    """Install an I-segment's mask section in the shared CoderState (fresh group 1 models, decision 5), with
    the group 1 step of ``group1_quant``. Encoder and decoder both call this."""
    st.begin_intra(replace(params, fap_quant=group1_quant(params.fap_quant)), [None, None, None, None])


def write_segment_header(bw: BitWriter, n: int, intra: bool) -> None:
    if intra:
        bw.write(TABLES_STREAM_ID, 4)
    if n == SEGMENT_LENGTH:
        bw.write_bit(1)
    else:
        bw.write_bit(0)
        bw.write(n - 1, 4)


def read_segment_header(br: BitReader, intra: bool) -> int:
    if intra:
        at = br.pos
        tid = br.read(4, "dct_tables_id")
        if tid != TABLES_STREAM_ID:
            raise BitstreamError(f"DCT tables id {tid}: this decoder has only table set {TABLES_STREAM_ID} "
                                 f"({TABLES_ID})", bit=at, frame=br.frame, field="dct_tables_id")
    if br.read_bit("segment_full"):
        return SEGMENT_LENGTH
    at = br.pos
    n = br.read(4, "segment_frames_minus1") + 1
    if n == SEGMENT_LENGTH:
        raise BitstreamError(f"a short segment of {n} frames (use segment_full)", bit=at, frame=br.frame,
                             field="segment_frames_minus1")
    return n


def write_blocks(bw: BitWriter, seg: Segment, first_frame_number: int = 0) -> None:
    """The blocks of all masked FAPs 3..68 of one segment."""
    for j, f in enumerate(seg.faps):
        where = f"frame {first_frame_number}, {FAPS[f].name}"
        write_block(bw, seg.levels[j], int(seg.dc_coded[j]), seg.intra, where)


def read_blocks(br: BitReader, n: int, *, intra: bool, quant: int, faps: np.ndarray, state: DctState) -> np.ndarray:
    """Decode the blocks of one n-frame segment: (n, len(faps)) int64 values of the masked FAPs 3..68."""
    if not len(faps):
        return np.zeros((n, 0), np.int64)
    rows = []
    prev = state.prev_dc
    new_prev = {}
    group_bits = state.group_bits
    for f in faps.tolist():
        fap = FAPS[f]
        at = br.pos
        dc, ac = read_block(br, n, intra, fap.name)
        group_bits[fap.group - 1] += br.pos - at
        if not intra:
            if f not in prev:
                raise BitstreamError(f"P-segment for {fap.name} with no previous segment to predict its DC from",
                                     bit=at, frame=br.frame, field=fap.name + ".dc")
            dc += predict_dc(*prev[f], n)
        ac[0] = dc
        new_prev[f] = (dc, n)
        rows.append(ac)
    state.prev_dc = new_prev
    dc_step, ac_step = steps(quant, QP[faps])
    return reconstruct(np.array(rows, dtype=np.int64), dc_step, ac_step).T


#: Default I-segment spacing in frames with start codes (every 4th segment): a decoder can join within 64 frames.
DEFAULT_INTRA_PERIOD = 4 * SEGMENT_LENGTH


def intra_period_for(intra_period: int | None, start_codes: bool) -> int:
    """The I-segment spacing to use. None: DEFAULT_INTRA_PERIOD with start codes; without them an I-segment
    cannot be reached by seeking, so (as codec.encoder's default policy does for I-planes) only mask changes
    start one. EncodeError for anything but a positive number of frames."""
    if intra_period is None:
        return DEFAULT_INTRA_PERIOD if start_codes else 1 << 62
    if not isinstance(intra_period, int) or intra_period < 1:
        raise EncodeError(f"intra period must be a positive number of frames, got {intra_period!r}")
    return intra_period


@dataclass
class DecodedSegment:
    """One decoded segment: n frames of the masked FAPs 3..68 and, when masked, the high-level fields."""

    n: int
    faps: np.ndarray  # 0-based FAP indices, increasing
    values: np.ndarray  # (n, len(faps)) int64
    viseme: np.ndarray | None  # (n, 4) or None when FAP 1 is not masked
    expression: np.ndarray | None  # (n, 6) or None when FAP 2 is not masked


def _write_group1(bw: BitWriter, st: CoderState, seq: FapSequence, seg: Segment) -> None:
    """Group 1 inside a segment: codec.bitstream_syntax's predictive coding, one plane's worth per frame."""
    q = st.fap_quant
    for t in range(seg.n):
        fr = seg.start + t
        number = int(seq.frame_numbers[fr])
        intra = seg.intra and t == 0
        if seq.mask[fr, 0]:
            vis = seq.viseme[fr]
            write_high_level(bw, st, "viseme", viseme_levels(vis, q, number), [int(vis[3])], intra, number)
        if seq.mask[fr, 1]:
            exp = seq.expression[fr]
            write_high_level(bw, st, "expression", expression_levels(exp, q, number), [int(exp[4]), int(exp[5])],
                             intra, number)


def _read_group1(br: BitReader, st: CoderState, n: int, intra: bool, mask: list[bool]):
    vis = np.zeros((n, 4), np.int64) if mask[0] else None
    exp = np.zeros((n, 6), np.int64) if mask[1] else None
    for t in range(n):
        first = intra and t == 0
        if vis is not None:
            values, flags = read_high_level(br, st, "viseme", first)
            vis[t] = values + flags
        if exp is not None:
            values, flags = read_high_level(br, st, "expression", first)
            exp[t] = values + flags
        if br.frame is not None:
            br.frame += 1
    if br.frame is not None:
        br.frame -= n
    return vis, exp


def scale_index_for(quant: int) -> int:
    """The FAP_SCALE index whose AC step matches predictive mode's step at fap_quant ``quant`` (or the largest
    scale below it): ``--quant`` means the same step in both modes."""
    if not isinstance(quant, int) or not 0 <= quant <= 31:
        raise EncodeError(f"fap_quant must be an integer 0..31, got {quant!r}")
    if quant == 0:
        return 0
    return max(i for i, s in enumerate(FAP_SCALE) if 0 < s <= quant)


def encode(seq: FapSequence, *, quant: int = 1, intra_period: int | None = None, start_codes: bool = False,
           scale_index: int | None = None) -> bytes:
    """An FBA stream of ``seq`` in DCT mode (codec.bitstream.encode's ``mode="dct"``; ``"auto"`` is codec.dct.auto).

    ``quant``: predictive mode's fap_quant (0 = lossless); the AC step is QP x ``quant`` as there, sent as the
    FAP_SCALE index ``scale_index_for(quant)``. ``scale_index``: the index itself (overrides ``quant``).

    ``intra_period``: frames between I-segments, rounded up to whole segments (a mask change also starts one);
    None: see ``intra_period_for``. ``start_codes``: a plane start code before every I-segment (resynchronisation
    points).
    """
    index = scale_index_for(quant) if scale_index is None else scale_index
    if not isinstance(index, int) or not 0 <= index < len(FAP_SCALE):
        raise EncodeError(f"FAP_SCALE index must be an integer 0..{len(FAP_SCALE) - 1}, got {index!r}")
    intra_period = intra_period_for(intra_period, start_codes)
    check_codable(seq)  # frames, frame numbers and magnitudes, as predictive mode (codec.bitstream_syntax)
    segments = plan(seq, index, intra_period)
    fps = frame_rate_fields(seq.fps)
    bw = BitWriter()
    bw.write(FBA_OBJECT_START_CODE, 32)  # a stream opens with a bare start code (what `fba info` looks for)
    st = CoderState()
    for seg in segments:
        if seg.intra and start_codes:
            bw.start_code(FBA_OBJECT_PLANE_START_CODE)
        write_plane_header(bw, PlaneHeader(seg.intra, frame_rate=fps if seg.intra else None, skip=seg.skipped))
        if seg.intra:
            mask = [bool(b) for b in seq.mask[seg.start]]
            interp = [bool(b) for b in seq.interpolate[seg.start]]
            params = IntraParams(index, mask_types_for(mask, interp), mask, 0, DCT)
            write_mask_section(bw, params)
            begin_i_segment(st, params)
        write_segment_header(bw, seg.n, seg.intra)
        if seq.mask[seg.start, 0] or seq.mask[seg.start, 1]:
            _write_group1(bw, st, seq, seg)
        write_blocks(bw, seg, int(seq.frame_numbers[seg.start]))
    bw.start_code(VISUAL_OBJECT_SEQUENCE_END_CODE)
    return bw.getvalue()


def decode_segment(br: BitReader, st: CoderState, state: DctState, *, intra: bool) -> DecodedSegment:
    """The data of one coding_type-1 plane, read after its plane header (and, for I-planes, its mask section,
    already installed by ``begin_i_segment`` and ``state.scale_index`` set)."""
    if not st.have_intra:
        raise br.error("P-segment before any I-segment", "is_intra")
    if intra:
        state.prev_dc = {}
    n = read_segment_header(br, intra)
    mask = st.mask
    vis = exp = None
    at = br.pos
    if mask[0] or mask[1]:
        vis, exp = _read_group1(br, st, n, intra, mask)
    mid = br.pos
    faps = np.array(st.faps, dtype=np.int64)
    values = read_blocks(br, n, intra=intra, quant=state.scale_index, faps=faps, state=state)
    state.group1_bits += mid - at
    state.group_bits[0] += mid - at
    state.block_bits += br.pos - mid
    state.frames += n
    state.short_segments += n < SEGMENT_LENGTH
    if intra:
        state.i_segments += 1
    else:
        state.p_segments += 1
    return DecodedSegment(n, faps, values, vis, exp)


def describe(state: DctState, total_bits: int | None = None) -> list[str]:
    """Lines for ``fba info`` about the DCT part of a stream (codec.bitstream.describe_stream adds them)."""
    segs = state.i_segments + state.p_segments
    lines = [
        f"coding mode:  DCT segments of {SEGMENT_LENGTH} frames (fba_object_coding_type 1)",
        f"tables:       {NOT_NORMATIVE}",
        f"segments:     {segs} ({state.i_segments} I, {state.p_segments} P, {state.short_segments} shorter than "
        f"{SEGMENT_LENGTH}) for {state.frames} frames",
    ]
    if segs:
        i = state.scale_index
        step = "lossless" if i == 0 else f"AC step QP x {FAP_SCALE[i]:g}, DC step 3x that"
        lines.append(f"quantiser:    fap_quant {i} is a FAP_SCALE index here: {step} (last I-segment)")
    if state.frames:
        per = f"{state.block_bits / state.frames:.1f} bits/frame FAPs 3-68"
        if state.group1_bits:
            per += f", {state.group1_bits / state.frames:.1f} bits/frame viseme/expression"
        if total_bits is not None:
            per += f", {total_bits / state.frames:.1f} bits/frame in all"
        lines.append(f"DCT bits:     {per}")
        used = [(g + 1, b) for g, b in enumerate(state.group_bits) if b]
        if used:
            lines.append("DCT bits per group: " + ", ".join(f"{g}: {b}" for g, b in used))
    return lines


# --- the seam codec.bitstream's decoder calls ------------------------------------------------------------------
def dct_state_of(st: CoderState) -> DctState:
    """The DCT decoder state riding on codec.bitstream_syntax.CoderState (created on first use).

    CoderState has no field for it (yet), so it is an attribute set here: the one place that knows its name.
    """
    state = getattr(st, "dct_state", None)
    if state is None:
        state = DctState()
        st.dct_state = state
    return state


def decode_segment_planes(r: BitReader, header: PlaneHeader, params: IntraParams | None, st: CoderState,
                          frame_number: int | None = None) -> list:
    """Decode the segment that starts at ``header`` (I-segment: ``params`` is its mask section, already read).

    Returns codec.bitstream_syntax.DecodedFrame objects, one per frame; unsent FAPs hold the previous value, as in
    predictive planes, and ``st.pred`` is left at the last frame's values. ``frame_number``: the number of the
    frame before this segment, when the caller knows it; else this module's own count, which after a resync
    (a fresh CoderState) starts from the reader's frame count ``r.frame``.
    """

    state = dct_state_of(st)
    if frame_number is not None:
        state.frame_number = frame_number
    elif state.frame_number < 0 and r.frame:
        state.frame_number = r.frame - 1
    if params is not None:
        begin_i_segment(st, params)
        state.scale_index = params.fap_quant
        state.interpolate = interpolate_flags(params)
    elif st.coding_type != DCT:
        raise r.error("P-segment after a predictive I-plane", "fba_object_coding_type")
    seg = decode_segment(r, st, state, intra=header.is_intra)
    state.frame_number += header.skip
    pred = st.pred
    faps = [int(f) for f in seg.faps]
    rows = seg.values.tolist()
    mask = list(st.mask)
    out = []
    for t in range(seg.n):
        for f, v in zip(faps, rows[t]):
            pred[f] = v
        state.frame_number += 1
        vis = [int(v) for v in seg.viseme[t]] if seg.viseme is not None else [0, 0, 0, 0]
        exp = [int(v) for v in seg.expression[t]] if seg.expression is not None else [0, 0, 0, 0, 0, 0]
        out.append(DecodedFrame(list(pred), mask, state.interpolate, vis, exp, state.frame_number))
    return out


def interpolate_flags(params: IntraParams) -> list[bool]:
    """Per FAP: not sent under a group of mask type 2 (the decoder interpolates it), as codec.bitstream does."""
    flags = [False] * len(params.mask)
    for g, t in enumerate(params.mask_types):
        if t == MASK_INTERPOLATE:
            for i in range(GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]):
                flags[i] = not params.mask[i]
    return flags
