"""The n-point DCT of one FAP's trajectory in a segment, its quantiser and the error bounds that follow.

Why a module of its own: the encoder, the decoder, the table designer (tools/design_dct_tables.py) and the tests
all need the same transform, the same steps and the same bounds; the bitstream syntax lives in codec.dct.stream.

The transform is the orthonormal DCT-II of length n (n = 16 for a full segment, 1..15 for a segment cut short by
the end of the sequence, a mask change or a frame gap). Coding a short segment with a short transform, instead of
padding it to 16, means the decoded frames carry no padding artefacts: there are no invented samples to leak.

Steps (spec 5.9 is UNVERIFIED recollection; the steps here are this project's own, see codec.dct.tables):
DC step = ``DC_AC_RATIO`` x AC step (the literature's "AC step = Q/3"), AC step = QP[fap] x FAP_SCALE[fap_quant]
(the plane header's fap_quant is an index into codec.dct.tables.FAP_SCALE in this mode; scale 1, index 7, is the
step of predictive mode at fap_quant 1). fap_quant 0 uses steps small enough that every value comes back exactly
(see ``error_bounds``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from codec.dct.tables import DC_AC_RATIO, FAP_SCALE, LOSSLESS_AC_STEP, SEGMENT_LENGTH


@lru_cache(maxsize=SEGMENT_LENGTH + 1)
def basis(n: int) -> np.ndarray:
    """Orthonormal DCT-II matrix C (n x n): coefficients = C @ x, x = C.T @ coefficients."""
    if not 1 <= n <= SEGMENT_LENGTH:
        raise ValueError(f"segment length {n} outside 1..{SEGMENT_LENGTH}")
    k = np.arange(n)[:, None]
    t = np.arange(n)[None, :]
    c = np.cos(np.pi * (2 * t + 1) * k / (2 * n)) * np.sqrt(2.0 / n)
    c[0, :] = np.sqrt(1.0 / n)
    c.setflags(write=False)
    return c


def steps(fap_quant: int, qp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(DC step, AC step) per FAP, in FAPU, for the FAPs whose QP values are given; fap_quant indexes FAP_SCALE."""
    qp = np.asarray(qp, dtype=np.float64)
    if fap_quant == 0:
        ac = np.full(qp.shape, LOSSLESS_AC_STEP)
    else:
        ac = qp * FAP_SCALE[fap_quant]
    return ac * DC_AC_RATIO, ac


def forward(x: np.ndarray) -> np.ndarray:
    """DCT of each row of x (K FAPs x n frames)."""
    x = np.asarray(x, dtype=np.float64)
    return x @ basis(x.shape[1]).T


#: The encoder's rounding offset for AC levels: level = floor(|c| / step + AC_ROUNDING). Below 0.5 it widens the
#: zero bin (a dead zone), which saves more bits than it costs error at equal RMS (measured with
#: tests/benchmarks/bench_dct.py: about 2 % fewer bits than plain rounding at 0.35). Not normative: a decoder
#: never sees it; the error bounds below account for it. DC levels are rounded to nearest.
AC_ROUNDING = 0.35

#: Rate-distortion tail dropping (codec.dct.segments.drop_tails, the encoder's choice): trailing AC levels of
#: magnitude 1 are set to 0 when that lowers D + lambda R, lambda = TAIL_LAMBDA x AC step^2 (D in squared FAPU,
#: R in bits), but only coefficients with |c| <= TAIL_DROP_LIMIT x AC step, which caps the error it adds.
#: Measured with tests/benchmarks/bench_dct.py: about 3 % fewer bits at equal RMS error. Off at fap_quant 0.
TAIL_LAMBDA = 0.3
TAIL_DROP_LIMIT = 1.0


def quantise(coeffs: np.ndarray, dc_step: np.ndarray, ac_step: np.ndarray) -> np.ndarray:
    """Levels, K x n int64: DC to nearest, AC with the dead zone of AC_ROUNDING (sign kept); the encoder's choice."""
    step = np.empty_like(coeffs)
    step[:, 0] = dc_step
    step[:, 1:] = ac_step[:, None]
    q = coeffs / step
    offset = np.full(q.shape[1], AC_ROUNDING)
    offset[0] = 0.5
    return (np.sign(q) * np.floor(np.abs(q) + offset)).astype(np.int64)


def reconstruct(levels: np.ndarray, dc_step: np.ndarray, ac_step: np.ndarray) -> np.ndarray:
    """Decoded FAP values (K x n int64) from levels: dequantise, inverse DCT, round to the nearest integer.

    Normative for this project's DCT mode: encoder and decoder both call this, so they agree to the bit.
    """
    levels = np.asarray(levels)
    n = levels.shape[1]
    coeffs = levels.astype(np.float64)
    coeffs[:, 0] *= dc_step
    coeffs[:, 1:] *= ac_step[:, None]
    return np.rint(coeffs @ basis(n)).astype(np.int64)


@lru_cache(maxsize=SEGMENT_LENGTH + 1)
def _ac_peak(n: int) -> float:
    """max over t of sum over k >= 1 of |C[k, t]|: how far the AC errors can pile up on one frame."""
    if n == 1:
        return 0.0
    return float(np.abs(basis(n)[1:, :]).sum(axis=0).max())


def error_bounds(n: int, dc_step: float, ac_step: float, *, tails_dropped: bool) -> tuple[float, float]:
    """(max |error|, RMS error) bounds for one FAP over one segment of n frames, output rounding included.

    The DC level is within dc/2 of its coefficient and each AC level within a = (1 - AC_ROUNDING) x ac, or
    a = TAIL_DROP_LIMIT x ac when the encoder may drop tails (``tails_dropped``), so the error e = C.T @ E with
    |E_0| <= dc/2 and |E_k| <= a. Then |e_t| <= dc/2 * C[0,t] + a * sum_k |C[k,t]|, and
    by Parseval the RMS over the segment is at most sqrt((dc^2 / 4 + (n-1) a^2) / n). Rounding the result to
    integers adds at most 0.5 to either bound; when the unrounded max bound is below 0.5, rounding restores
    every value exactly (max 0).
    """
    a = max(1.0 - min(AC_ROUNDING, 0.5), TAIL_DROP_LIMIT if tails_dropped else 0.0) * ac_step
    peak = dc_step / 2 / np.sqrt(n) + a * _ac_peak(n)
    rms = float(np.sqrt((dc_step**2 / 4 + (n - 1) * a**2) / n))
    if peak < 0.5:
        return 0.0, 0.0
    return float(peak + 0.5), rms + 0.5
