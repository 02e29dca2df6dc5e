"""DCT (segment) coding mode: fba_object_coding_type 1, segments of 16 face object planes.

The mode of ISO/IEC 14496-2 that trades 16 frames of delay for fewer bits on smooth motion (spec 5.9, whose
content is UNVERIFIED recollection). Built to the known structure with this project's own tables
(codec.tables_dct): streams in this mode decode only with FBA Studio; predictive streams are the
interoperable ones. codec.bitstream writes and reads the plane headers and dispatches here for the segment
data; this module owns what follows the header of a segment's plane.

Segment data (after the plane header; an I-segment's header is an I-plane header with coding_type 1 and
fap_quant = the DCT quantiser; a P-segment's header is a P-plane header):

    segment_full            1     1: SEGMENT_LENGTH frames; 0: a short segment, the length follows
    segment_frames_minus1   4     only if segment_full == 0 (1..15 frames)
    group 1                       if FAP 1 or 2 is masked: per frame, codec.bitstream's predictive viseme and
                                  expression coding (frame 0 of an I-segment intra, the rest inter)
    for each masked FAP 3..68, in increasing order:
        block                     codec.dct_vlc: DC (intra, or difference to the previous segment's DC), AC
                                  run/level pairs, EOB

Error bounds (codec.dct_transform.error_bounds): per FAP and segment of n frames, with AC step
s = QP x fap_quant and DC step 3s, max |error| <= 3s/(2 sqrt n) + s/2 * P(n) + 0.5 with P(16) = 3.42, and
RMS error <= s sqrt((9 + n - 1)/(4n)) + 0.5; fap_quant 0 is lossless.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from codec.bitio import BitReader, BitWriter
from codec.dct_segments import Segment, predict_dc
from codec.dct_transform import reconstruct, steps
from codec.dct_vlc import read_block, write_block
from codec.errors import BitstreamError
from codec.faps import FAPS, QP
from codec.tables_dct import SEGMENT_LENGTH, TABLES_ID

CODING_TYPE = 1
#: What ``fba info`` and the docs say about these streams (one sentence, one place).
NOT_NORMATIVE = (
    f"DCT mode uses {TABLES_ID}: the standard's tables are not public, so this stream decodes only with "
    "FBA Studio; predictive-mode streams are the interoperable ones"
)
#: user_data carried in DCT streams, so the stream itself says where its tables come from.
USER_DATA = ("FBA Studio: " + TABLES_ID + "; decodes only with FBA Studio").encode("ascii")


@dataclass
class DctState:
    """What a decoder carries from segment to segment: each FAP's last DC level and segment length."""

    prev_dc: dict[int, tuple[int, int]] = field(default_factory=dict)


def write_segment_header(bw: BitWriter, n: int) -> None:
    if n == SEGMENT_LENGTH:
        bw.write_bit(1)
    else:
        bw.write_bit(0)
        bw.write(n - 1, 4)


def read_segment_header(br: BitReader) -> int:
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
    k = len(faps)
    levels = np.zeros((k, n), np.int64)
    prev = state.prev_dc
    for j, f in enumerate(faps):
        f = int(f)
        name = FAPS[f].name
        at = br.pos
        dc, ac = read_block(br, n, intra, name)
        if not intra:
            if f not in prev:
                raise BitstreamError(f"P-segment for {name} with no previous segment to predict its DC from",
                                     bit=at, frame=br.frame, field=name + ".dc")
            dc += predict_dc(*prev[f], n)
        ac[0] = dc
        levels[j] = ac
    state.prev_dc = {int(f): (int(levels[j, 0]), n) for j, f in enumerate(faps)}
    if not k:
        return np.zeros((n, 0), np.int64)
    dc_step, ac_step = steps(quant, QP[faps])
    return reconstruct(levels, dc_step, ac_step).T
