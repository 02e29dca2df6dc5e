"""The n-point DCT of one FAP's trajectory in a segment, its quantiser and the error bounds that follow.

Why a module of its own: the encoder, the decoder, the table designer (tools/design_dct_tables.py) and the tests
all need the same transform, the same steps and the same bounds; the bitstream syntax lives in codec.dct.

The transform is the orthonormal DCT-II of length n (n = 16 for a full segment, 1..15 for a segment cut short by
the end of the sequence, a mask change or a frame gap). Coding a short segment with a short transform, instead of
padding it to 16, means the decoded frames carry no padding artefacts: there are no invented samples to leak.

Steps (spec 5.9 is UNVERIFIED recollection; the steps here are this project's own, see codec.tables_dct):
DC step = ``DC_AC_RATIO`` x AC step (the literature's "AC step = Q/3"), AC step = QP[fap] x fap_quant, the same
step the predictive coder uses, so one quantiser value means about the same error in both modes. fap_quant 0
uses steps small enough that every value comes back exactly (see ``error_bounds``).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from codec.tables_dct import DC_AC_RATIO, LOSSLESS_AC_STEP, SEGMENT_LENGTH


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
    """(DC step, AC step) per FAP, in FAPU, for the FAPs whose QP values are given."""
    qp = np.asarray(qp, dtype=np.float64)
    if fap_quant == 0:
        ac = np.full(qp.shape, LOSSLESS_AC_STEP)
    else:
        ac = qp * float(fap_quant)
    return ac * DC_AC_RATIO, ac


def forward(x: np.ndarray) -> np.ndarray:
    """DCT of each row of x (K FAPs x n frames)."""
    x = np.asarray(x, dtype=np.float64)
    return x @ basis(x.shape[1]).T


def quantise(coeffs: np.ndarray, dc_step: np.ndarray, ac_step: np.ndarray) -> np.ndarray:
    """Nearest levels (round half away from zero), K x n int64; the encoder's choice, not normative."""
    step = np.empty_like(coeffs)
    step[:, 0] = dc_step
    step[:, 1:] = ac_step[:, None]
    q = coeffs / step
    return (np.sign(q) * np.floor(np.abs(q) + 0.5)).astype(np.int64)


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


def error_bounds(n: int, dc_step: float, ac_step: float) -> tuple[float, float]:
    """(max |error|, RMS error) bounds for one FAP over one segment of n frames, output rounding included.

    Each level is within half a step of its coefficient, so the error e = C.T @ E with |E_0| <= dc/2 and
    |E_k| <= ac/2. Then |e_t| <= dc/2 * C[0,t] + ac/2 * sum_k |C[k,t]|, and by Parseval the RMS over the
    segment is at most sqrt((dc^2 + (n-1) ac^2) / (4n)). Rounding the result to integers adds at most 0.5 to
    either bound; when the unrounded max bound is below 0.5, rounding restores every value exactly (max 0).
    """
    peak = dc_step / 2 / np.sqrt(n) + ac_step / 2 * _ac_peak(n)
    rms = float(np.sqrt((dc_step**2 + (n - 1) * ac_step**2) / (4 * n)))
    if peak < 0.5:
        return 0.0, 0.0
    return float(peak + 0.5), rms + 0.5
