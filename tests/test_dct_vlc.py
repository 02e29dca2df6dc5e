"""codec.dct.vlc: one FAP's block to bits and back, escapes, and corrupt blocks."""

from __future__ import annotations

import numpy as np
import pytest

from codec.bitio import BitReader, BitWriter
from codec.dct.tables import AC_EOB, AC_ESC, AC_MAX_CATEGORY, DC_EMPTY, DC_MAX_CATEGORY, SEGMENT_LENGTH
from codec.dct.vlc import N_AC_SYMBOLS, ac_pairs, ac_symbol, block_symbols, pair_bits, read_block, tables, write_block
from codec.errors import BitstreamError, EncodeError


def roundtrip(levels, dc, intra=True):
    bw = BitWriter()
    write_block(bw, levels, dc, intra)
    br = BitReader(bw.getvalue())
    got_dc, got = read_block(br, len(levels), intra, "f")
    assert br.pos == bw.bit_length
    return got_dc, got


@pytest.mark.parametrize("intra", [True, False])
def test_blocks_round_trip(intra):
    rng = np.random.default_rng(1)
    for n in (1, 2, 7, SEGMENT_LENGTH):
        for _ in range(50):
            levels = rng.integers(-6, 7, n) * (rng.random(n) < 0.4)
            levels[0] = 0
            dc = int(rng.integers(-5000, 5000))
            got_dc, got = roundtrip(levels, dc, intra)
            assert got_dc == dc and got[1:] == list(levels[1:])


def test_large_levels_use_the_escape_and_survive():
    big = (1 << AC_MAX_CATEGORY) + 123
    levels = [0, 0, 0, -big, 1, 0, big * 1000, 0]
    assert ac_symbol(2, big) == AC_ESC
    got_dc, got = roundtrip(levels, -(1 << (DC_MAX_CATEGORY - 1)))
    assert got[1:] == levels[1:] and got_dc == -(1 << (DC_MAX_CATEGORY - 1))


def test_dc_beyond_the_table_is_an_encode_error():
    with pytest.raises(EncodeError, match="DC value"):
        write_block(BitWriter(), [0, 0], 1 << DC_MAX_CATEGORY, True, "frame 0, open_jaw")


def test_symbols_counted_by_the_designer_are_the_ones_written():
    levels = [9, 0, 3, 0, 0, -1, 0, 0]
    assert ac_pairs(levels) == [(1, 3), (2, -1)]
    cat, syms = block_symbols(levels, 9)
    assert cat == 4 and syms[-1] == AC_EOB and len(syms) == 3
    bw = BitWriter()
    write_block(bw, levels, 9, True)
    dc_tab, _, ac_tab = tables()
    extra = (1 + 3) + (1 + 1) + (1 + 0)  # DC sign+mantissa, two AC signs+mantissas
    assert bw.bit_length == dc_tab.bits(cat) + sum(ac_tab.bits(s) for s in syms) + extra


def test_all_tables_cover_their_alphabets():
    dc_i, dc_p, ac = tables()
    assert len(dc_i) == len(dc_p) == DC_EMPTY + 1 == DC_MAX_CATEGORY + 2 and len(ac) == N_AC_SYMBOLS


@pytest.mark.parametrize("intra", [True, False])
def test_an_empty_block_is_one_dc_code(intra):
    dc_tab, dc_inter_tab, ac_tab = tables()
    tab = dc_tab if intra else dc_inter_tab
    bw = BitWriter()
    write_block(bw, [0] * SEGMENT_LENGTH, 0, intra)
    assert bw.bit_length == tab.bits(DC_EMPTY) < tab.bits(0) + ac_tab.bits(AC_EOB)
    assert roundtrip([0] * SEGMENT_LENGTH, 0, intra) == (0, [0] * SEGMENT_LENGTH)
    assert block_symbols([0] * 5, 0) == (DC_EMPTY, [])
    # DC 0 with an AC coefficient is not empty: category 0, then the AC pair and EOB
    assert block_symbols([0, 0, 1, 0], 0) == (0, [ac_symbol(1, 1), AC_EOB])


def _bits_of(symbols_and_raw):
    bw = BitWriter()
    for item in symbols_and_raw:
        item(bw)
    return bw.getvalue()


def test_run_beyond_the_segment_is_reported_with_position_and_field():
    _, _, ac_tab = tables()
    dc_tab = tables()[0]
    data = _bits_of([lambda b: dc_tab.write(b, 0), lambda b: ac_tab.write(b, ac_symbol(5, 1)), lambda b: b.write(0, 8)])
    with pytest.raises(BitstreamError) as e:
        read_block(BitReader(data), 4, True, "open_jaw")
    assert e.value.field == "open_jaw.ac" and e.value.bit == dc_tab.bits(0)
    assert "beyond the 4-frame segment" in str(e.value)


def test_endless_escape_prefix_is_refused():
    _, _, ac_tab = tables()
    dc_tab = tables()[0]
    data = _bits_of([lambda b: dc_tab.write(b, 0), lambda b: ac_tab.write(b, AC_ESC), lambda b: b.write(0, 5),
                     lambda b: b.write(0, 40)])
    with pytest.raises(BitstreamError, match="prefix longer"):
        read_block(BitReader(data), SEGMENT_LENGTH, True, "open_jaw")


def test_truncated_block_is_an_error_not_a_crash():
    bw = BitWriter()
    write_block(bw, [0, 5, 0, -3], 77, True)
    data = bw.getvalue()
    for cut in range(len(data)):
        with pytest.raises(BitstreamError):
            read_block(BitReader(data[:cut]), 4, True, "f")


def test_pair_bits_counts_what_write_block_writes():
    rng = np.random.default_rng(4)
    for _ in range(200):
        run = int(rng.integers(0, SEGMENT_LENGTH - 1))
        level = int(rng.choice([-1, 1]) * rng.integers(1, 1 << (AC_MAX_CATEGORY + 3)))
        levels = [0] * (run + 1) + [level]
        bw_one = BitWriter()
        write_block(bw_one, levels, 0, True)
        dc_tab, _, ac_tab = tables()
        assert bw_one.bit_length == dc_tab.bits(0) + pair_bits(run, level) + ac_tab.bits(AC_EOB)
