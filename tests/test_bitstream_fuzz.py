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


# --- hostile input: bounded memory and time (issue 17) ------------------------------------------------------------
def _held_stream(p_planes: int, skip: int = 0) -> bytes:
    """An I-plane with nothing masked, then ``p_planes`` empty P-planes (6 bits each); the first skips ``skip``."""
    from codec.bitio import BitWriter

    w = BitWriter()
    w.write(0x000001BA, 32)
    w.write_bits_str("1 01 0 0 0 00000" + " 100" * 10 + " 0 0 0000 01")  # I-plane: no FAP, no range, empty segment
    for k in range(p_planes):
        if k == 0 and skip:
            w.write_bits_str("0 01 1")
            for _ in range(skip // 15):
                w.write(15, 4)
            w.write(skip % 15, 4)
            w.write_bits_str("01")
        else:
            w.write_bits_str("0 01 0 01")  # P-plane, FAPs, no skip; the empty FAP segment's flush
    w.start_code(0x000001B1)
    return w.getvalue()


def _peak_bytes(fn) -> tuple[int, object]:
    import tracemalloc

    tracemalloc.start()
    try:
        out = fn()
    except BitstreamError as e:
        out = e
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak, out


def test_the_issues_skip_amplification_is_refused_at_the_field_in_little_memory():
    data = _held_stream(1, skip=1_999_990)
    assert 66_600 < len(data) < 66_800  # the issue's 66,684-byte case, give or take its I-plane
    t = time.perf_counter()
    peak, out = _peak_bytes(lambda: decode(data))
    assert isinstance(out, BitstreamError) and out.field == "number_of_frames_to_skip"
    assert "MAX_FRAMES" in str(out) and 0 <= out.bit < len(data) * 8
    assert peak < 4_000_000 and time.perf_counter() - t < 5


def test_empty_planes_cost_memory_in_proportion_to_the_stream():
    data = _held_stream(20_000)
    peak, out = _peak_bytes(lambda: decode(data, fill_skipped=False))
    assert len(out) == 20_001
    # ~1 KB per input byte: a 6-bit plane becomes a dense frame of ~770 bytes (68 int64 values, masks, fields)
    assert peak < 1.25 * 1024 * len(data)
    gaps = _held_stream(3, skip=5000)
    assert len(decode(gaps)) == 5004 and len(decode(gaps, fill_skipped=False)) == 4


def test_more_frames_than_the_limit_are_refused_with_the_limit_named():
    from codec.bitstream import decode_full
    from codec.bitstream_syntax import MAX_FRAMES

    data = _held_stream(1500)
    with pytest.raises(BitstreamError, match="more frames than the limit of 1000") as e:
        decode_full(data, max_frames=1000)
    assert e.value.frame == 1000 and 0 < e.value.bit < len(data) * 8
    assert len(decode_full(data, max_frames=1501).sequence) == 1501
    assert decode_full(data, max_frames=10 * MAX_FRAMES).sequence.frame_numbers[-1] == 1500  # capped, not raised
    with pytest.raises(BitstreamError, match="MAX_FRAMES"):
        decode(_held_stream(2, skip=MAX_FRAMES))
