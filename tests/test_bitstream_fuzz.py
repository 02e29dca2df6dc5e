"""Fuzz: truncations, bit flips, byte splices and random bytes. Every case decodes or raises BitstreamError."""

import random
import time

import numpy as np
import pytest

from codec.bitstream import decode, encode
from codec.errors import BitstreamError
from codec.sequence import FapSequence


def _sample(seed: int, n: int = 14) -> FapSequence:
    rng = np.random.default_rng(seed)
    seq = FapSequence.empty(n)
    cols = rng.choice(np.arange(2, 68), size=12, replace=False)
    seq.mask[:, cols] = True
    seq.mask[n // 2:, cols[:3]] = False  # a mask change mid-stream
    seq.values[:, cols] = np.cumsum(rng.integers(-30, 31, (n, 12)), axis=0)
    seq.mask[:, 0] = seq.mask[:, 1] = True
    seq.viseme[:] = np.c_[rng.integers(0, 15, (n, 2)), rng.integers(0, 64, n), rng.integers(0, 2, n)]
    seq.expression[:] = np.c_[rng.integers(0, 7, n), rng.integers(0, 64, n), rng.integers(0, 7, n),
                              rng.integers(0, 64, n), rng.integers(0, 2, (n, 2))]
    seq.frame_numbers = np.cumsum(rng.integers(1, 3, n)) - 1
    return seq


STREAMS = [encode(_sample(s), quant=q, start_codes=sc, policy=p)
           for s, q, sc, p in [(1, 1, False, "default"), (2, 4, True, "plain"), (3, 0, True, "default"),
                               (4, 31, False, "plain")]]
try:  # the decoder hands coding_type 1 planes to codec.dct.stream: its streams must fail just as cleanly
    import codec.dct.stream  # noqa: F401

    DCT_STREAMS = [encode(_sample(5), quant=2, mode="dct", start_codes=True)]
except ImportError:
    DCT_STREAMS = []


def _mutations(rng: random.Random, data: bytes):
    kind = rng.randrange(5)
    b = bytearray(data)
    if kind == 0:  # truncation
        return bytes(b[: rng.randrange(len(b))])
    if kind == 1:  # bit flips
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(4, len(b))
            b[i] ^= 1 << rng.randrange(8)
        return bytes(b)
    if kind == 2:  # random bytes after a valid object start code
        return b[:4] + bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 200)))
    if kind == 3:  # splice: overwrite a run with random bytes
        i = rng.randrange(4, len(b))
        for j in range(i, min(len(b), i + rng.randint(1, 8))):
            b[j] = rng.getrandbits(8)
        return bytes(b)
    return bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 64)))  # pure noise


@pytest.mark.parametrize("resync", [False, True])
def test_fuzz_every_case_decodes_or_raises_bitstream_error(resync):
    rng = random.Random(20261214 + resync)
    start = time.perf_counter()
    outcomes = {"decoded": 0, "error": 0}
    for case in range(1500):
        corpus = STREAMS + DCT_STREAMS
        data = _mutations(rng, corpus[case % len(corpus)])
        t0 = time.perf_counter()
        try:
            seq = decode(data, resync=resync, fill_skipped=case % 2 == 0)
            assert len(seq) <= len(data) * 8 * 16  # a plane costs at least a few bits, a skip group 4 bits
            outcomes["decoded"] += 1
        except BitstreamError as e:
            assert e.bit is None or 0 <= e.bit <= len(data) * 8 + 64, (case, str(e))
            outcomes["error"] += 1
        assert time.perf_counter() - t0 < 2.0, f"case {case} took too long"
    assert outcomes["error"] > 100 and outcomes["decoded"] > 10, outcomes
    assert time.perf_counter() - start < 40


def test_intact_streams_decode():
    for data in STREAMS + DCT_STREAMS:
        assert len(decode(data, fill_skipped=False)) == 14


def test_huge_skip_counts_are_refused_not_filled():
    from codec.bitio import BitWriter

    w = BitWriter()
    w.write(0x000001BA, 32)
    w.write_bits_str("1 01 0 0 1")  # I-plane, no rate, no time code, skip_frames 1
    for _ in range(140_000):
        w.write(15, 4)  # 2.1 million frames skipped: a 70 kB stream asking for gigabytes
    w.write(0, 4)
    with pytest.raises(BitstreamError, match="limit"):
        decode(w.getvalue())


def test_hostile_skip_count_is_bounded():
    from codec.bitio import BitWriter

    w = BitWriter()
    w.write(0x000001BA, 32)
    w.write_bits_str("1 01 0 0 1")  # I-plane, no rate, no time code, skip_frames 1
    for _ in range(5000):
        w.write(15, 4)  # an endless skip count
    data = w.getvalue()
    with pytest.raises(BitstreamError) as e:
        decode(data)
    assert e.value.field is not None


def test_data_after_the_end_code_is_an_error_zero_padding_is_not():
    data = STREAMS[0]
    assert len(decode(data + bytes(7), fill_skipped=False)) == 14
    with pytest.raises(BitstreamError, match="after visual_object_sequence_end_code"):
        decode(data + b"\x00\x42")
