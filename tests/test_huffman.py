"""codec.dct.huffman: length-limited canonical codes, round trips, and errors at the end of the stream."""

from __future__ import annotations

import math
import random

import pytest

from codec.bitio import BitReader, BitWriter
from codec.dct.huffman import HuffmanTable, canonical_codes, code_lengths
from codec.errors import BitstreamError


def kraft(lengths):
    return sum(2.0 ** -x for x in lengths)


def test_lengths_of_a_textbook_example():
    # counts 45, 13, 12, 16, 9, 5 (CLRS 16.3): optimal lengths 1, 3, 3, 3, 4, 4
    assert code_lengths([45, 13, 12, 16, 9, 5], 16) == [1, 3, 3, 3, 4, 4]


def test_limit_is_respected_and_code_stays_complete():
    fib = [1, 1]
    while len(fib) < 30:
        fib.append(fib[-1] + fib[-2])
    free = code_lengths(fib, 40)
    assert max(free) == 29  # Fibonacci counts make the deepest possible tree
    limited = code_lengths(fib, 12)
    assert max(limited) == 12
    assert kraft(limited) == pytest.approx(1.0)
    # the limit costs little: the average length grows by under 2 %
    cost = lambda ls: sum(c * x for c, x in zip(fib, ls))  # noqa: E731
    assert cost(limited) < 1.02 * cost(free)


def test_zero_counts_still_get_codes():
    lengths = code_lengths([100, 0, 0, 5], 8)
    assert all(x > 0 for x in lengths) and kraft(lengths) == pytest.approx(1.0)
    assert lengths[0] == min(lengths)


def test_canonical_codes_are_prefix_free():
    lengths = code_lengths([random.Random(3).randint(0, 1000) for _ in range(50)], 10)
    codes = canonical_codes(lengths)
    words = [format(c, f"0{n}b") for c, n in zip(codes, lengths)]
    for a in words:
        for b in words:
            assert a is b or not b.startswith(a)


def test_incomplete_lengths_are_refused():
    with pytest.raises(ValueError, match="complete"):
        canonical_codes([1, 2])


@pytest.mark.parametrize("seed", range(3))
def test_round_trip_of_random_symbols(seed):
    rng = random.Random(seed)
    counts = [rng.randint(0, 500) for _ in range(40)]
    table = HuffmanTable("test", code_lengths(counts, 9))
    symbols = [rng.randrange(40) for _ in range(2000)]
    bw = BitWriter()
    for s in symbols:
        table.write(bw, s)
    assert bw.bit_length == sum(table.bits(s) for s in symbols)
    br = BitReader(bw.getvalue())
    assert [table.read(br) for _ in symbols] == symbols
    assert br.pos == bw.bit_length


def test_average_length_is_near_the_entropy():
    counts = [600, 200, 100, 50, 25, 25]
    lengths = code_lengths(counts, 16)
    total = sum(counts)
    entropy = -sum(c / total * math.log2(c / total) for c in counts)
    avg = sum(c * x for c, x in zip(counts, lengths)) / total
    assert entropy <= avg < entropy + 1


def test_reading_past_the_end_names_the_position():
    table = HuffmanTable("t", [1, 2, 3, 3])  # codes 0, 10, 110, 111
    br = BitReader(b"\xff")  # 111 111 11 -> two symbols then a cut code
    assert table.read(br) == 3 and table.read(br) == 3
    with pytest.raises(BitstreamError) as e:
        table.read(br, field="x")
    assert e.value.bit == 6 and e.value.field == "x"
    br.pos = 8
    with pytest.raises(BitstreamError, match="end of stream"):
        table.read(br)
