"""``fba encode --mode auto``: the coding mode with fewer bits at no larger error, per sequence or per chunk.

Why the error is measured, not bounded: the two modes' guaranteed bounds have different shapes (predictive:
|error| <= qstep/2 on every value; DCT: per segment, see codec.dct.transform.error_bounds), so "the same
error" is taken as the same RMS: predictive mode at the requested fap_quant sets the error budget, by decoding
it, and DCT mode must not exceed it. The error is ``normalised_rms``: RMS over all sent values of FAPs 3..68 of
(decoded - original) / QP[fap], so that rotations in AU and small displacements in FAPU weigh alike.

Per chunk: without start codes the stream may switch modes at an I-plane. The sequence is cut into chunks of
CHUNK_FRAMES; each chunk gets the squared-error budget that the whole-sequence predictive stream spends on it,
and takes the smaller of predictive mode (if within its budget) and the coarsest DCT quantiser within it. The
chunked stream is used when it is smaller than the better single-mode stream, so ``auto`` never loses to either
mode, and its total squared error never exceeds the predictive stream's. (With start codes the chunks' start
codes would lose their byte alignment when joined, so ``auto`` then decides per sequence only.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from codec.bitio import FBA_OBJECT_START_CODE, VISUAL_OBJECT_SEQUENCE_END_CODE, BitWriter
from codec.dct import stream as dct
from codec.dct.segments import plan, reconstruction
from codec.dct.tables import FAP_SCALE, SEGMENT_LENGTH
from codec.decoder import decode
from codec.encoder import encode_predictive
from codec.faps import QP
from codec.sequence import FapSequence

#: Frames per chunk of the per-chunk choice (a multiple of the segment length: the DCT segments stay full).
CHUNK_FRAMES = 4 * SEGMENT_LENGTH


def _sq_errors(seq: FapSequence, values: np.ndarray) -> np.ndarray:
    """Per frame, the sum over sent FAPs 3..68 of ((decoded - original) / QP)^2."""
    err = (values[:, 2:] - seq.values[:, 2:]) / QP[2:]
    return np.where(seq.mask[:, 2:], err * err, 0.0).sum(axis=1)


def _decoded_values(seq: FapSequence, decoded: FapSequence) -> np.ndarray:
    idx = np.searchsorted(decoded.frame_numbers, seq.frame_numbers, side="right") - 1
    if len(decoded) == 0 or (idx < 0).any():
        raise ValueError("decoded sequence does not cover the original's frames")
    return decoded.values[idx]


def _rms(seq: FapSequence, sq: np.ndarray) -> float:
    n = int(seq.mask[:, 2:].sum())
    return float(np.sqrt(sq.sum() / n)) if n else 0.0


def normalised_rms(seq: FapSequence, decoded: FapSequence) -> float:
    """RMS of (decoded - original) / QP over the sent FAP 3..68 values; ``decoded`` is matched by frame number
    (it may hold skipped frames or not)."""
    return _rms(seq, _sq_errors(seq, _decoded_values(seq, decoded)))


def planned_rms(seq: FapSequence, segments: list) -> float:
    """normalised_rms of what the DCT decoder will output for ``segments`` (no bits written)."""
    return _rms(seq, _sq_errors(seq, reconstruction(seq, segments)))


def _coarsest_dct(seq: FapSequence, budget: float, period: int, quant: int) -> tuple[int, float]:
    """(largest FAP_SCALE index whose planned squared error is within ``budget``, that error). Index 0 is lossless,
    so there always is one. With FAP 1 or 2 sent, the index must also keep the viseme/expression step no coarser
    than predictive mode's at ``quant`` (those values are not in the RMS)."""
    high_level = bool(seq.mask[:, :2].any())
    for q in range(len(FAP_SCALE) - 1, 0, -1):
        if high_level and dct.group1_quant(q) > max(quant, 1):
            continue
        err = float(_sq_errors(seq, reconstruction(seq, plan(seq, q, period))).sum())
        if err <= budget * (1 + 1e-12):
            return q, err
    return 0, 0.0


@dataclass
class Choice:
    """What ``choose`` compared and chose: the winner's bytes and each candidate's bits and error."""

    mode: str  # "predictive", "dct" or "chunks" (each chunk in its better mode)
    data: bytes
    predictive_bits: int
    predictive_rms: float
    dct_bits: int
    dct_rms: float
    dct_quant: int  # FAP_SCALE index of the whole-sequence DCT candidate
    chunk_modes: list[str] | None = None  # per chunk, when mode == "chunks"

    def summary(self) -> str:
        out = (f"auto chose {self.mode} ({len(self.data) * 8} bits): predictive {self.predictive_bits} bits "
               f"(RMS {self.predictive_rms:.3f} QP), DCT at scale {FAP_SCALE[self.dct_quant]:g} "
               f"(index {self.dct_quant}) {self.dct_bits} bits (RMS {self.dct_rms:.3f} QP)")
        if self.chunk_modes:
            out += f"; chunks: {', '.join(self.chunk_modes)}"
        return out


def _plane_bits(data: bytes) -> tuple[int, int]:
    """(value, length) of the bits between the object start code and the stuffing before the end code."""
    if data[:4] != FBA_OBJECT_START_CODE.to_bytes(4, "big") or data[-4:] != VISUAL_OBJECT_SEQUENCE_END_CODE.to_bytes(
            4, "big"):
        raise ValueError("not a complete FBA stream")
    last = data[-5]
    ones = 0
    while ones < 8 and (last >> ones) & 1:
        ones += 1
    if ones == 8 or (last >> ones) & 1:
        raise ValueError("no next_start_code() stuffing before the end code")
    end = (len(data) - 4) * 8 - (ones + 1)
    body = int.from_bytes(data[4:-4], "big") >> ((len(data) - 8) * 8 - (end - 32))
    return body, end - 32


def _chunk(seq: FapSequence, a: int, b: int) -> FapSequence:
    """Frames a..b-1 as a sequence of their own whose frame numbers continue from frame a-1 (skips stay right)."""
    sub = seq.slice(a, b)
    if a:
        sub.frame_numbers = sub.frame_numbers - (int(seq.frame_numbers[a - 1]) + 1)
    return sub


def choose(seq: FapSequence, *, quant: int = 1, intra_period: int | None = None, start_codes: bool = False,
           policy: str = "default", chunk_frames: int = CHUNK_FRAMES) -> Choice:
    """The smallest of: predictive mode at ``quant``, DCT mode at the coarsest quantiser within predictive mode's
    error, and (without start codes) a stream of chunks each coded in its better mode within its error budget.
    Ties go to predictive mode, the interoperable one."""
    def predictive(s: FapSequence) -> tuple[bytes, np.ndarray]:
        data = encode_predictive(s, quant=quant, intra_period=intra_period, start_codes=start_codes, policy=policy)
        return data, _sq_errors(s, _decoded_values(s, decode(data)))

    period = dct.intra_period_for(intra_period, start_codes)
    pred, pred_sq = predictive(seq)
    q, dct_err = _coarsest_dct(seq, float(pred_sq.sum()), period, quant)
    dct_data = dct.encode(seq, scale_index=q, intra_period=period, start_codes=start_codes)
    n_sent = int(seq.mask[:, 2:].sum())
    dct_rms = float(np.sqrt(dct_err / n_sent)) if n_sent else 0.0
    best = Choice("dct" if len(dct_data) < len(pred) else "predictive", dct_data if len(dct_data) < len(pred) else pred,
                  len(pred) * 8, _rms(seq, pred_sq), len(dct_data) * 8, dct_rms, q)
    if start_codes or len(seq) <= chunk_frames:
        return best

    bw = BitWriter()
    bw.write(FBA_OBJECT_START_CODE, 32)
    modes = []
    for a in range(0, len(seq), chunk_frames):
        b = min(a + chunk_frames, len(seq))
        sub = _chunk(seq, a, b)
        budget = float(pred_sq[a:b].sum())
        p_data, p_sq = predictive(sub)
        cq, _ = _coarsest_dct(sub, budget, period, quant)
        d_data = dct.encode(sub, scale_index=cq, intra_period=period)
        use_dct = len(d_data) < len(p_data) or float(p_sq.sum()) > budget * (1 + 1e-12)
        modes.append("dct" if use_dct else "predictive")
        bw.write(*_plane_bits(d_data if use_dct else p_data))
    bw.start_code(VISUAL_OBJECT_SEQUENCE_END_CODE)
    mixed = bw.getvalue()
    if len(mixed) < len(best.data):
        best.mode, best.data, best.chunk_modes = "chunks", mixed, modes
    return best
