"""Property-based round trips (hypothesis): random masks changing mid-stream, frame-number gaps, repeated frames,
visemes and expressions (blend and intensities often near 63), values at the limits of what each fap_quant can
code; both policies, quant 0..31, start codes on and off. Each stream is also decoded by the simple reference
decoder of tests/fba_reference.py (written from the spec text, sharing no syntax code), which must agree value
for value (issue 17)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codec.bitstream import decode, encode
from codec.bitstream_syntax import max_levels, qstep
from codec.errors import EncodeError
from codec.faps import QP
from codec.sequence import FapSequence
from tests.fba_reference import decode_reference


def _sequence(seed: int, n: int, quant: int, extreme: bool, repeats: bool, gaps: bool, hl: bool) -> FapSequence:
    rng = np.random.default_rng(seed)
    seq = FapSequence.empty(n)
    limit = np.array([max_levels(quant) * qstep(i, quant) if i >= 2 else 0 for i in range(68)])
    masks = [rng.random(68) < rng.uniform(0.1, 0.9) for _ in range(rng.integers(1, 4))]
    change_at = sorted(rng.integers(0, n, len(masks) - 1)) if n else []
    k = 0
    for t in range(n):
        while k < len(change_at) and t >= change_at[k]:
            k += 1
        seq.mask[t] = masks[min(k, len(masks) - 1)]
        if rng.random() < 0.3:
            seq.interpolate[t] = rng.random(68) < 0.5
    seq.mask[:, :2] = hl and seq.mask[:, :2]
    walk = np.cumsum(rng.integers(-3, 4, (n, 68)) * QP * max(quant, 1), axis=0)
    vals = np.clip(walk, -limit, limit)
    if extreme:  # jumps between the two ends of the range
        ends = rng.random((n, 68)) < 0.2
        vals = np.where(ends, np.where(rng.random((n, 68)) < 0.5, -limit, limit), vals)
    seq.values[:] = vals
    def hl_value(size):  # blend / intensity: half of them near the top, where fap_quant 2, 4, 8... give 64
        return np.where(rng.random(size) < 0.5, rng.integers(0, 64, size), rng.integers(55, 64, size))

    seq.viseme[:] = np.c_[rng.integers(0, 15, (n, 2)), hl_value(n), rng.integers(0, 2, n)]
    seq.expression[:] = np.c_[rng.integers(0, 7, n), hl_value(n), rng.integers(0, 7, n),
                              hl_value(n), rng.integers(0, 2, (n, 2))]
    if repeats:
        for t in range(1, n):
            if rng.random() < 0.3:
                for a in (seq.values, seq.mask, seq.interpolate, seq.viseme, seq.expression):
                    a[t] = a[t - 1]
    seq.frame_numbers = np.cumsum(rng.integers(1, 4 if gaps else 2, n)) - 1
    return seq


def _check(seq: FapSequence, out: FapSequence, quant: int, plain: bool) -> None:
    fns = seq.frame_numbers
    if not np.array_equal(out.frame_numbers, np.arange(fns[0], fns[-1] + 1) if len(fns) else fns):
        assert set(out.frame_numbers.tolist()) <= set(fns.tolist())
    if plain:
        assert np.array_equal(out.frame_numbers, fns)
    idx = np.searchsorted(out.frame_numbers, fns, side="right") - 1
    assert (idx >= 0).all()
    assert np.array_equal(out.mask[idx], seq.mask)
    half = np.array([qstep(i, quant) for i in range(68)]) / 2 if quant else np.full(68, 0.5)
    err = np.abs(np.where(seq.mask, out.values[idx] - seq.values, 0))[:, 2:]
    assert (err <= half[2:]).all(), f"max error {err.max()}"
    qh = max(quant, 1) / 2
    v = seq.mask[:, 0]
    assert np.array_equal(out.viseme[idx][v][:, [0, 1, 3]], seq.viseme[v][:, [0, 1, 3]])
    assert (np.abs(out.viseme[idx][v][:, 2] - seq.viseme[v][:, 2]) <= qh).all()
    e = seq.mask[:, 1]
    assert np.array_equal(out.expression[idx][e][:, [0, 2, 4, 5]], seq.expression[e][:, [0, 2, 4, 5]])
    assert (np.abs(out.expression[idx][e][:, [1, 3]] - seq.expression[e][:, [1, 3]]) <= qh).all()
    # mask type 2: what was flagged for interpolation among unsent FAPs comes back flagged
    flagged = seq.interpolate & ~seq.mask
    assert (out.interpolate[idx] | ~flagged).all()


def _agrees_with_the_reference(data: bytes, out: FapSequence) -> None:
    ref = decode_reference(data)
    assert [p.frame_number for p in ref] == out.frame_numbers.tolist()
    for k, p in enumerate(ref):
        assert p.mask == out.mask[k].tolist()
        assert p.values == {i + 1: int(out.values[k, i]) for i in range(2, 68) if out.mask[k, i]}
        if p.viseme is not None:
            assert list(p.viseme) == out.viseme[k].tolist()
        if p.expression is not None:
            assert list(p.expression) == out.expression[k].tolist()


def test_no_frames_is_refused():
    with pytest.raises(EncodeError, match="no frames"):
        encode(FapSequence.empty(0))


@settings(max_examples=120, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 40), quant=st.integers(0, 31),
       policy=st.sampled_from(["plain", "default"]), start_codes=st.booleans(), extreme=st.booleans(),
       repeats=st.booleans(), gaps=st.booleans(), hl=st.booleans(), period=st.sampled_from([None, 1, 7, 25]))
def test_round_trip_within_the_quantiser_bound(seed, n, quant, policy, start_codes, extreme, repeats, gaps, hl,
                                               period):
    seq = _sequence(seed, n, quant, extreme, repeats, gaps, hl)
    data = encode(seq, quant=quant, policy=policy, start_codes=start_codes, intra_period=period)
    out = decode(data, fill_skipped=False)
    _check(seq, out, quant, policy == "plain")
    _agrees_with_the_reference(data, out)
    filled = decode(data)
    assert len(filled) == seq.frame_numbers[-1] - seq.frame_numbers[0] + 1
    _check(seq, filled, quant, False)


@settings(max_examples=5, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), quant=st.sampled_from([1, 3, 8, 31]))
def test_no_drift_over_long_sequences(seed, quant):
    seq = _sequence(seed, 1000, quant, False, False, False, False)
    seq.mask[:] = seq.mask[0]
    out = decode(encode(seq, quant=quant, intra_period=10_000), fill_skipped=False)
    _check(seq, out, quant, False)
