"""BitWriter/BitReader: MSB-first layout, start-code stuffing (decision 6), errors past the end."""

import random

import pytest

from codec.bitio import FBA_OBJECT_PLANE_START_CODE, FBA_OBJECT_START_CODE, BitReader, BitWriter, stuffing_bits
from codec.errors import BitstreamError


def test_msb_first_layout():
    w = BitWriter()
    w.write(0b101, 3)
    w.write_bit(1)
    w.write(0xA, 4)
    w.write(0x1234, 16)
    assert w.bit_length == 24
    assert w.getvalue() == bytes([0b10111010, 0x12, 0x34])


def test_partial_byte_is_zero_padded_and_bits_string():
    w = BitWriter()
    w.write_bits_str("1 1 0")
    assert w.getvalue() == bytes([0b11000000])
    assert w.bits() == "110"


@pytest.mark.parametrize("used, expect", [(0, "01111111"), (1, "0111111"), (6, "01"), (7, "0")])
def test_stuffing_bits(used, expect):
    value, n = stuffing_bits(used)
    assert format(value, f"0{n}b") == expect
    w = BitWriter()
    w.write(0, used)
    w.next_start_code()
    assert w.bits()[used:] == expect
    assert w.bit_length % 8 == 0


def test_start_code_round_trip_and_peeking():
    w = BitWriter()
    w.start_code(FBA_OBJECT_START_CODE)
    w.write(0b1, 1)
    w.start_code(FBA_OBJECT_PLANE_START_CODE)
    data = w.getvalue()
    assert data[:5] == b"\x7f\x00\x00\x01\xba"
    r = BitReader(data)
    assert r.start_code_next() == FBA_OBJECT_START_CODE
    assert r.nextbits_bytealigned(32) == FBA_OBJECT_START_CODE  # looks past the 0x7F stuffing
    assert r.read_start_code(FBA_OBJECT_START_CODE) == FBA_OBJECT_START_CODE
    assert r.read_bit() == 1
    assert r.nextbits_bytealigned(32) == FBA_OBJECT_PLANE_START_CODE
    assert r.read_start_code() == FBA_OBJECT_PLANE_START_CODE
    assert r.bits_left == 0


def test_random_round_trip():
    rng = random.Random(1)
    fields = [(rng.getrandbits(n), n) for n in (rng.randint(0, 40) for _ in range(2000))]
    w = BitWriter()
    for v, n in fields:
        w.write(v, n)
    r = BitReader(w.getvalue())
    for v, n in fields:
        assert r.read(n) == v
    assert r.pos == w.bit_length


def test_read_past_end_names_bit_and_field():
    r = BitReader(b"\xff")
    r.read(5)
    with pytest.raises(BitstreamError) as e:
        r.read(4, field="fap_quant")
    assert e.value.bit == 5 and e.value.field == "fap_quant"
    assert "fap_quant" in str(e.value) and "bit offset 5" in str(e.value)
    r.read(3)
    with pytest.raises(BitstreamError):
        r.read_bit("is_intra")


def test_pos_is_settable_but_bounded():
    r = BitReader(b"\x0f")
    r.pos = 4
    assert r.read(4) == 0xF
    with pytest.raises(BitstreamError):
        r.pos = 9


def test_malformed_stuffing_rejected_and_lenient_mode_reports():
    r = BitReader(b"\x00\x00\x01\xba")
    with pytest.raises(BitstreamError):
        r.next_start_code()
    assert r.next_start_code(lenient=True) is False  # bare aligned start code accepted, caller is told
    assert r.read(32) == FBA_OBJECT_START_CODE
    r = BitReader(bytes([0b10111111]))
    r.read(1)
    with pytest.raises(BitstreamError):
        r.read_start_code()  # stuffing must start with '0'


def test_write_rejects_values_too_wide():
    w = BitWriter()
    with pytest.raises(ValueError):
        w.write(4, 2)
    with pytest.raises(ValueError):
        w.write(-1, 3)


def test_find_start_code():
    r = BitReader(b"\x12\x7f\x00\x00\x01\xbb\x55")
    assert r.find_start_code() == 16
    assert r.find_start_code(FBA_OBJECT_PLANE_START_CODE) == 16
    assert r.find_start_code(FBA_OBJECT_START_CODE) is None
