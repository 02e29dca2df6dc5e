"""Variable-length codes of the DCT mode: one FAP's levels in a segment <-> bits.

Why apart from codec.dct.stream: the table designer (tools/design_dct_tables.py) counts the very symbols written here,
so symbol mapping and bit syntax live in one module that both use.

Per FAP and segment (the layout is this project's design; spec 5.9 is UNVERIFIED):

    dc        DC category code (intra table in I-segments: the level; inter table in P-segments: the level
              minus the prediction), then sign and mantissa bits; or DC_EMPTY, which ends the block there
    ac        (run, size category) codes (1-D, in frequency order, no zig-zag), each followed by a sign bit and
              the mantissa bits; ESC codes carry run, sign and an Exp-Golomb magnitude; EOB ends the block
              (always sent)
"""

from __future__ import annotations

from functools import lru_cache

from codec.bitio import BitReader, BitWriter
from codec.dct.huffman import HuffmanTable
from codec.dct.tables import (
    AC_EOB,
    AC_ESC,
    AC_LENGTHS,
    AC_MAX_CATEGORY,
    AC_MAX_RUN,
    AC_RUN_BITS,
    DC_EMPTY,
    DC_INTER_LENGTHS,
    DC_INTRA_LENGTHS,
    DC_MAX_CATEGORY,
    ESCAPE_MAX_PREFIX,
)
from codec.errors import BitstreamError, EncodeError

N_AC_SYMBOLS = 2 + (AC_MAX_RUN + 1) * AC_MAX_CATEGORY
N_DC_SYMBOLS = DC_EMPTY + 1


def ac_symbol(run: int, magnitude: int) -> int:
    """Symbol index of a (run, |level|) pair, or AC_ESC when its size category needs the escape."""
    cat = magnitude.bit_length()
    if cat > AC_MAX_CATEGORY:
        return AC_ESC
    return 2 + run * AC_MAX_CATEGORY + cat - 1


def pair_bits(run: int, level: int) -> int:
    """Bits of one (run, level) pair as write_block writes it: code, sign, mantissa (or the escape's fields)."""
    mag = abs(int(level))
    sym = ac_symbol(run, mag)
    ac_tab = tables()[2]
    if sym == AC_ESC:
        return ac_tab.bits(sym) + AC_RUN_BITS + 1 + 2 * mag.bit_length() - 1
    return ac_tab.bits(sym) + mag.bit_length()


def dc_category(value: int) -> int:
    return abs(int(value)).bit_length()


def ac_pairs(levels) -> list[tuple[int, int]]:
    """(run of zeros, level) pairs of the AC levels levels[1:], in order; trailing zeros are the EOB's."""
    out = []
    run = 0
    for v in levels[1:]:
        v = int(v)
        if v:
            out.append((run, v))
            run = 0
        else:
            run += 1
    return out


def block_symbols(levels, dc_value: int) -> tuple[int, list[int]]:
    """(DC symbol, AC symbols incl. EOB) of one block: what the table designer counts."""
    syms = [ac_symbol(r, abs(v)) for r, v in ac_pairs(levels)]
    if not syms and dc_value == 0:
        return DC_EMPTY, []
    syms.append(AC_EOB)
    return dc_category(dc_value), syms


@lru_cache(maxsize=1)
def tables() -> tuple[HuffmanTable, HuffmanTable, HuffmanTable]:
    """(DC intra, DC inter, AC) tables from codec.dct.tables, built once."""
    if len(DC_INTRA_LENGTHS) != N_DC_SYMBOLS or len(DC_INTER_LENGTHS) != N_DC_SYMBOLS:
        raise RuntimeError("codec.dct.tables: DC tables do not fit DC_MAX_CATEGORY; rerun tools/design_dct_tables.py")
    if len(AC_LENGTHS) != N_AC_SYMBOLS:
        raise RuntimeError("codec.dct.tables: AC table does not fit the AC alphabet; rerun tools/design_dct_tables.py")
    return (
        HuffmanTable("DC intra", DC_INTRA_LENGTHS),
        HuffmanTable("DC inter", DC_INTER_LENGTHS),
        HuffmanTable("AC run/level", AC_LENGTHS),
    )


def _write_exp_golomb(bw: BitWriter, value: int) -> None:
    v = value + 1
    n = v.bit_length()
    bw.write(0, n - 1)
    bw.write(v, n)


def _read_exp_golomb(br: BitReader, field: str) -> int:
    at = br.pos
    zeros = 0
    while not br.read_bit(field):
        zeros += 1
        if zeros > ESCAPE_MAX_PREFIX:
            raise BitstreamError(f"escape magnitude prefix longer than {ESCAPE_MAX_PREFIX} zeros", bit=at,
                                 frame=br.frame, field=field)
    return ((1 << zeros) | br.read(zeros, field)) - 1


def write_block(bw: BitWriter, levels, dc_value: int, intra: bool, where: str = "") -> None:
    """Write one FAP's block: ``dc_value`` is the DC level (intra) or its difference to the prediction (inter)."""
    dc_tab, dc_inter_tab, ac_tab = tables()
    pairs = ac_pairs(levels)
    if dc_value == 0 and not pairs:
        (dc_tab if intra else dc_inter_tab).write(bw, DC_EMPTY)
        return
    cat = dc_category(dc_value)
    if cat > DC_MAX_CATEGORY:
        raise EncodeError(f"{where}: DC value {dc_value} beyond the DC table's {DC_MAX_CATEGORY} categories")
    (dc_tab if intra else dc_inter_tab).write(bw, cat)
    if cat:  # sign bit, then the cat - 1 bits below the leading one: one field of cat bits
        bw.write(((dc_value < 0) << (cat - 1)) | (abs(dc_value) - (1 << (cat - 1))), cat)
    for run, v in pairs:
        mag = abs(v)
        sym = ac_symbol(run, mag)
        ac_tab.write(bw, sym)
        if sym == AC_ESC:
            bw.write(run, AC_RUN_BITS)
            bw.write_bit(v < 0)
            _write_exp_golomb(bw, mag - 1)
        else:
            cat = mag.bit_length()
            bw.write(((v < 0) << (cat - 1)) | (mag - (1 << (cat - 1))), cat)
    ac_tab.write(bw, AC_EOB)


def read_block(br: BitReader, n: int, intra: bool, field: str) -> tuple[int, list[int]]:
    """Read one block of an n-frame segment: (DC value as coded, the n levels with levels[0] = 0)."""
    dc_tab, dc_inter_tab, ac_tab = tables()
    cat = (dc_tab if intra else dc_inter_tab).read(br, field + ".dc")
    if cat == DC_EMPTY:
        return 0, [0] * n
    dc = 0
    if cat:
        bits = br.read(cat, field + ".dc")
        top = 1 << (cat - 1)
        dc = top | (bits & (top - 1))
        if bits & top:
            dc = -dc
    levels = [0] * n
    k = 1
    while True:
        at = br.pos
        sym = ac_tab.read(br, field + ".ac")
        if sym == AC_EOB:
            return dc, levels
        if sym == AC_ESC:
            run = br.read(AC_RUN_BITS, field + ".ac")
            neg = br.read_bit(field + ".ac")
            mag = _read_exp_golomb(br, field + ".ac") + 1
        else:
            run, c1 = divmod(sym - 2, AC_MAX_CATEGORY)
            bits = br.read(c1 + 1, field + ".ac")
            neg = bits >> c1
            mag = (1 << c1) | (bits & ((1 << c1) - 1))
        k += run
        if k >= n:
            raise BitstreamError(f"AC coefficient {k} beyond the {n}-frame segment", bit=at, frame=br.frame,
                                 field=field + ".ac")
        levels[k] = -mag if neg else mag
        k += 1
