"""How a FapSequence is cut into DCT segments, and the levels of each segment (the encoder's side of the mode).

Why apart from the syntax (codec.dct.stream): the table designer, the benchmark and the mode chooser need the levels
and the reconstruction without writing bits.

Rules (this project's design; spec 5.9 is UNVERIFIED):
* a segment holds at most SEGMENT_LENGTH consecutive frames;
* a mask change ends the segment and starts an I-segment (the mask is sent only in I-planes);
* a gap in the frame numbers ends the segment; the next one says how many frames were skipped (the first
  segment skips the frames before the first frame number);
* runs of SKIP_MIN_RUN or more frames that repeat the frame before them are left out the same way;
* an I-segment starts when ``intra_period`` frames or more have passed since the last I-segment began;
* a segment cut short by any of these (or by the end) is coded with a transform of its own length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from codec.dct.tables import SEGMENT_LENGTH
from codec.dct.transform import TAIL_DROP_LIMIT, TAIL_LAMBDA, forward, quantise, reconstruct, steps
from codec.dct.vlc import pair_bits
from codec.faps import QP
from codec.sequence import FapSequence


@dataclass
class Segment:
    """One segment: frames start..start+n-1 of the sequence, the FAP 3..68 it codes and their levels."""

    start: int
    n: int
    intra: bool
    skipped: int  # frames skipped before this segment (frame-number gap)
    faps: np.ndarray  # 0-based indices (2..67) of the masked low-level FAPs, increasing
    levels: np.ndarray  # (K, n) int64
    dc_coded: np.ndarray  # (K,) int64: the DC level (intra) or its difference to the prediction (inter)
    recon: np.ndarray  # (K, n) int64: what the decoder will output


def predict_dc(prev_level: int, prev_n: int, n: int) -> int:
    """DC prediction from the previous segment of the same FAP, rescaled when the lengths differ.

    The orthonormal DC level is sqrt(n) x mean / step, so a level from a segment of another length is scaled by
    sqrt(n / prev_n). Both sides compute this with the same float operations (IEEE sqrt is exact-rounded).
    """
    if prev_n == n:
        return prev_level
    return int(np.rint(prev_level * np.sqrt(n / prev_n)))


def drop_tails(levels: np.ndarray, coeffs: np.ndarray, ac_step: np.ndarray) -> None:
    """Zero trailing AC levels of magnitude 1 where that lowers D + lambda R (in place; see TAIL_LAMBDA).

    For each block, every cut after a nonzero level is tried (only levels of magnitude 1 with
    |c| <= TAIL_DROP_LIMIT x step may fall), and the cut of least cost is kept.
    """
    for j in range(levels.shape[0]):
        row = levels[j]
        nz = np.nonzero(row[1:])[0] + 1
        if not len(nz) or abs(int(row[nz[-1]])) != 1:
            continue
        step = float(ac_step[j])
        c = coeffs[j]
        lam = TAIL_LAMBDA * step * step
        bits = []
        total = 0
        prev = 0
        for k in nz:
            total += pair_bits(int(k - prev - 1), int(row[k]))
            bits.append(total)
            prev = k
        best_cost = lam * bits[-1]
        best_cut = len(nz)
        added = 0.0
        for t in range(len(nz) - 1, -1, -1):
            k = nz[t]
            if abs(int(row[k])) != 1 or abs(c[k]) > TAIL_DROP_LIMIT * step:
                break
            added += c[k] * c[k] - (c[k] - row[k] * step) ** 2
            cost = added + lam * (bits[t - 1] if t else 0)
            if cost < best_cost:
                best_cost, best_cut = cost, t
        row[nz[best_cut:]] = 0


#: Runs of at least this many frames that repeat the frame before them are not coded: the segment ends, the
#: next one skips them (skip_frames), and a decoder holds the last frame, as it does for any skipped frame. A
#: held pose then costs nothing and decodes at no cost. Shorter runs stay inside segments, where they are cheap
#: and where cutting the segment would cost more than it saves.
SKIP_MIN_RUN = 4


def repeats(seq: FapSequence) -> np.ndarray:
    """Per frame: it equals the frame before it (mask, sent values, high-level fields, interpolation flags) and
    follows it without a gap in the frame numbers."""
    F = len(seq)
    out = np.zeros(F, bool)
    if F < 2:
        return out
    m = seq.mask
    same = (m[1:] == m[:-1]).all(axis=1)
    same &= (np.where(m[1:], seq.values[1:] - seq.values[:-1], 0) == 0).all(axis=1)
    same &= ~m[1:, 0] | (seq.viseme[1:] == seq.viseme[:-1]).all(axis=1)
    same &= ~m[1:, 1] | (seq.expression[1:] == seq.expression[:-1]).all(axis=1)
    same &= (seq.interpolate[1:] == seq.interpolate[:-1]).all(axis=1)
    same &= np.diff(seq.frame_numbers) == 1
    out[1:] = same
    return out


def coded_frames(seq: FapSequence, skip_repeats: bool = True) -> np.ndarray:
    """Per frame: whether it is coded (False inside runs of SKIP_MIN_RUN repeated frames; the last frame, which
    tells the decoder where the sequence ends, is always coded)."""
    F = len(seq)
    coded = np.ones(F, bool)
    if not skip_repeats:
        return coded
    rep = repeats(seq)
    t = 1
    while t < F - 1:
        if rep[t]:
            r = t
            while r < F - 1 and rep[r]:
                r += 1
            if r - t >= SKIP_MIN_RUN:
                coded[t:r] = False
            t = r
        t += 1
    return coded


def boundaries(seq: FapSequence, intra_period: int, skip_repeats: bool = True) -> list[tuple[int, int, bool, int]]:
    """(start, n, intra, skipped) of each segment; ``skipped`` counts frame numbers between this segment and the
    previous coded frame (gaps in the input and repeated frames left out)."""
    out: list[tuple[int, int, bool, int]] = []
    F = len(seq)
    nums = seq.frame_numbers
    coded = coded_frames(seq, skip_repeats)
    start = 0
    prev = -1  # index of the last coded frame
    last_i = None
    while start < F:
        if not coded[start]:
            start += 1
            continue
        n = 1
        while (
            n < SEGMENT_LENGTH
            and start + n < F
            and coded[start + n]
            and np.array_equal(seq.mask[start + n], seq.mask[start])
            and nums[start + n] == nums[start + n - 1] + 1
        ):
            n += 1
        mask_changed = prev < 0 or not np.array_equal(seq.mask[start], seq.mask[prev])
        intra = mask_changed or last_i is None or start - last_i >= intra_period
        if intra:
            last_i = start
        skipped = int(nums[0]) if prev < 0 else int(nums[start] - nums[prev] - 1)
        out.append((start, n, intra, skipped))
        prev = start + n - 1
        start += n
    return out


def plan(seq: FapSequence, quant: int, intra_period: int = 4 * SEGMENT_LENGTH, *, rdo: bool = True,
         skip_repeats: bool = True) -> list[Segment]:
    """All segments of ``seq`` with their levels and reconstruction at ``quant`` (fap_quant 0..31).

    ``rdo``: drop tails (``drop_tails``; never at fap_quant 0). The table designer plans without it, so that the
    tables do not depend on themselves. ``skip_repeats``: leave runs of repeated frames out (``coded_frames``)."""
    if not 0 <= quant <= 31:
        raise ValueError(f"fap_quant {quant} outside 0..31")
    if intra_period < 1:
        raise ValueError(f"intra period {intra_period} must be at least 1 frame")
    segments: list[Segment] = []
    prev: dict[int, tuple[int, int]] = {}
    for start, n, intra, skipped in boundaries(seq, intra_period, skip_repeats):
        faps = np.nonzero(seq.mask[start, 2:])[0] + 2
        x = seq.values[start : start + n, faps].T  # (K, n); constant mask: every value sent
        dc_step, ac_step = steps(quant, QP[faps])
        if len(faps):
            coeffs = forward(x)
            levels = quantise(coeffs, dc_step, ac_step)
            if rdo and quant:
                drop_tails(levels, coeffs, ac_step)
        else:
            levels = np.zeros((0, n), np.int64)
        dc_coded = levels[:, 0].copy()
        if not intra:
            for j, f in enumerate(faps):
                pl, pn = prev[int(f)]
                dc_coded[j] -= predict_dc(pl, pn, n)
        prev = {int(f): (int(levels[j, 0]), n) for j, f in enumerate(faps)}
        recon = reconstruct(levels, dc_step, ac_step) if len(faps) else np.zeros((0, n), np.int64)
        segments.append(Segment(start, n, intra, skipped, faps, levels, dc_coded, recon))
    return segments


def reconstruction(seq: FapSequence, segments: list[Segment]) -> np.ndarray:
    """(F, 68) decoded low-level values implied by ``segments`` (unmasked entries 0); frames left out as repeats
    hold the frame before them, as a decoder shows them."""
    out = np.zeros((len(seq), 68), np.int64)
    covered = np.zeros(len(seq), bool)
    for s in segments:
        out[s.start : s.start + s.n, s.faps] = s.recon.T
        covered[s.start : s.start + s.n] = True
    for t in np.nonzero(~covered)[0]:
        if t:
            out[t] = out[t - 1]
    return out
