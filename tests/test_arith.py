"""The arithmetic coder against a literal transcription of spec 5.7 (decreasing cumulative tables, linear updates),
the 22-zeros stuffing (decision 2) and the segment-end re-alignment (decision 1)."""

import random

import pytest

from codec.arith import MAX_FREQUENCY, cumulative, decode_segment, encode_segment, uniform_model, update
from codec.bitio import BitReader, BitWriter
from codec.bitstream import decode, encode
from codec.errors import BitstreamError
from codec.sequence import FapSequence

TOP, Q1, Q2, Q3 = 65535, 16384, 32768, 49152


def reference_encode(models: list[list[int]], symbols: list[int], adapt: bool) -> str:
    """Spec 5.7 as written: cumul tables in decreasing order, emit + pending, flush, 22-zeros stuffing."""
    out: list[str] = []
    zr = 0

    def put(b: int) -> None:
        nonlocal zr
        if zr == 22:
            out.append("1")
            zr = 0
        out.append(str(b))
        zr = zr + 1 if b == 0 else 0

    low, high, pending = 0, TOP, 0
    for cumul, s in zip(models, symbols):
        length = high - low + 1
        high = low - 1 + (length * cumul[s]) // cumul[0]
        low = low + (length * cumul[s + 1]) // cumul[0]
        while True:
            if high < Q2:
                put(0)
                for _ in range(pending):
                    put(1)
                pending = 0
            elif low >= Q2:
                put(1)
                for _ in range(pending):
                    put(0)
                pending = 0
                low -= Q2
                high -= Q2
            elif low >= Q1 and high < Q3:
                pending += 1
                low -= Q1
                high -= Q1
            else:
                break
            low, high = 2 * low, 2 * high + 1
        if adapt:
            if cumul[0] == MAX_FREQUENCY:
                n = len(cumul) - 1
                freq = [(cumul[k] - cumul[k + 1] + 1) // 2 for k in range(n)]
                cumul[n] = 0
                for k in range(n - 1, -1, -1):
                    cumul[k] = cumul[k + 1] + freq[k]
            for k in range(s + 1):
                cumul[k] += 1
    pending += 1
    b = 0 if low < Q1 else 1
    put(b)
    for _ in range(pending):
        put(1 - b)
    return "".join(out)


def _cases(seed: int, count: int):
    rng = random.Random(seed)
    for _ in range(count):
        sizes = [rng.choice([1, 2, 3, 7, 15, 29, 121, 241, 3721]) for _ in range(rng.randint(1, 6))]
        k = rng.randint(0, 400)
        idx = [rng.randrange(len(sizes)) for _ in range(k)]
        spread = rng.choice([0, 0.3, 1, 4, 50])
        syms = [min(sizes[i] - 1, max(0, int(rng.gauss(sizes[i] // 2, spread)))) for i in idx]
        if rng.random() < 0.2:  # long zero runs: the last symbol of a big alphabet, over and over
            syms = [sizes[i] - 1 for i in idx]
        yield sizes, idx, syms, rng.random() < 0.7


@pytest.mark.parametrize("seed", range(4))
def test_bits_equal_the_literal_spec_coder(seed):
    for sizes, idx, syms, adapt in _cases(seed, 60):
        ref_models = [[n - k for k in range(n + 1)] for n in sizes]
        models = [uniform_model(n) for n in sizes]
        expect = reference_encode([ref_models[i] for i in idx], syms, adapt)
        w = BitWriter()
        encode_segment(w, [models[i] for i in idx], syms, adapt)
        assert w.bits() == expect
        assert [cumulative(m) for m in models] == ref_models  # the same model state afterwards
        r = BitReader(w.getvalue() + bytes([0xA5]))
        fresh = [uniform_model(n) for n in sizes]
        assert decode_segment(r, [fresh[i] for i in idx], adapt) == syms
        assert r.pos == len(expect)  # re-aligned right after the flush bits


def test_halving_at_max_frequency_matches_the_spec():
    m = uniform_model(5)
    ref = [5 - k for k in range(6)]
    syms = [3] * (MAX_FREQUENCY + 40)
    w = BitWriter()
    encode_segment(w, [m] * len(syms), syms, True)
    assert w.bits() == reference_encode([ref] * len(syms), syms, True)
    assert cumulative(m) == ref and m[0] < MAX_FREQUENCY


def test_stuffing_after_22_zeros_and_corrupt_stuffing_rejected():
    n = 3721
    syms = [n - 1] * 12  # the last symbol owns the bottom of the interval: ~12 '0' bits each
    w = BitWriter()
    encode_segment(w, [uniform_model(n) for _ in syms], syms, False)
    bits = w.bits()
    assert "0" * 22 + "1" in bits and "0" * 23 not in bits
    r = BitReader(w.getvalue())
    assert decode_segment(r, [uniform_model(n) for _ in syms], False) == syms
    # a stuffing bit that is not '1' inside the segment is corrupt
    at = bits.index("0" * 22) + 22
    bad = bits[:at] + "0" + bits[at + 1:]
    data = _pack(bad + "0" * 40)
    with pytest.raises(BitstreamError):
        decode_segment(BitReader(data), [uniform_model(n) for _ in syms], False)


def _pack(bits: str) -> bytes:
    bits += "0" * (-len(bits) % 8)
    return int(bits, 2).to_bytes(len(bits) // 8, "big")


def test_update_matches_the_spec_table():
    m = uniform_model(7)
    ref = [7 - k for k in range(8)]
    rng = random.Random(9)
    for _ in range(500):
        s = rng.randrange(7)
        update(m, s)
        for k in range(s + 1):
            ref[k] += 1
    assert cumulative(m) == ref


def test_realignment_undoes_false_stuffing_discards():
    """Decision 1's example: viseme (7, 7, 31) then expression (6, 63, 6, 63) at fap_quant 1."""
    seq = FapSequence.empty(2)
    seq.mask[:, 0] = seq.mask[:, 1] = True
    seq.viseme[:] = [7, 7, 31, 0]
    seq.expression[:] = [6, 63, 6, 63, 0, 0]
    data = encode(seq, quant=1)
    out = decode(data)
    assert out.equals(seq)


def test_truncated_segment_raises():
    w = BitWriter()
    syms = [5, 9, 1, 0, 14] * 10
    encode_segment(w, [uniform_model(15) for _ in syms], syms, False)
    data = w.getvalue()[: len(w.getvalue()) // 2]
    with pytest.raises(BitstreamError):
        decode_segment(BitReader(data), [uniform_model(15) for _ in syms], False)
