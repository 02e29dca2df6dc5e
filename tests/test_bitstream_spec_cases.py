"""Issue 17's three departures from the spec text, each on the issue's hex case, decoded by the project and by
the simple reference decoder of tests/fba_reference.py (written from the spec text), which must agree."""

from __future__ import annotations

import numpy as np
import pytest

from codec.bitstream import decode, encode
from codec.errors import BitstreamError
from codec.sequence import FapSequence
from muscles.resolve import blend_expression, blend_viseme, default_library
from tests.fba_reference import RefError, decode_reference

# what the project wrote before the fix for 4 frames of FAP 3, then FAPs 3+4 (unsent ranges stored as 0)
OLD_RANGE_CASE = bytes.fromhex("000001bab19001960002492490f87ffff07fffe1ffffc1ffff945f280cb80012492482c01ffffc21ff"
                               "ffc9a0a0467f000001b1")
START_CODE_BEFORE_P = bytes.fromhex("000001ba7f000001bbb19001960002492490f87ffff07fffe1ffffc1ffff94"
                                    "000001bb2f8f000001b1")
INTENSITY_64 = bytes.fromhex("000001bab19002ac9249243ffffffffffffffffffc96b22f000001b1")


def _range_case() -> FapSequence:
    s = FapSequence.empty(4)
    s.mask[:, 2] = True
    s.mask[2:, 3] = True
    s.values[:, 2] = [100, 104, 100, 96]
    s.values[2:, 3] = [-10, -12]
    return s


def _agree(data: bytes) -> FapSequence:
    """Decode with both decoders and check they agree plane for plane, value for value."""
    seq = decode(data, fill_skipped=False)
    ref = decode_reference(data)
    assert [p.frame_number for p in ref] == seq.frame_numbers.tolist()
    for k, p in enumerate(ref):
        assert p.mask == seq.mask[k].tolist()
        assert p.values == {i + 1: int(seq.values[k, i]) for i in range(2, 68) if seq.mask[k, i]}
        if p.viseme is not None:
            assert list(p.viseme) == seq.viseme[k].tolist()
        if p.expression is not None:
            assert list(p.expression) == seq.expression[k].tolist()
    return seq


def test_an_unsent_range_keeps_its_previous_value_not_zero():
    """At plane 2, FAP 4 becomes masked while the I-max range is kept: its range is the spec 5.4 default, so the
    old stream (coded with range 0) desynchronises at plane 3 in both decoders, as in the spec-following one."""
    with pytest.raises(RefError):
        decode_reference(OLD_RANGE_CASE)
    with pytest.raises(BitstreamError) as e:
        decode(OLD_RANGE_CASE)
    assert e.value.frame == 3
    data = encode(_range_case())
    assert data != OLD_RANGE_CASE
    seq = _agree(data)
    assert seq.values[:, 2].tolist() == [100, 104, 100, 96]
    assert seq.values[2:, 3].tolist() == [-10, -12]


@pytest.mark.parametrize("quant", [1, 2, 8, 31])
@pytest.mark.parametrize("policy", ["default", "plain"])
def test_masks_that_come_and_go_keep_both_decoders_in_step(quant, policy):
    """FAPs masked, unmasked and masked again over I-planes that keep some ranges: FAPs 3-6 steady and positive,
    FAPs 7-10 joining with negative values (a fitted I-max of 0 that the old encoder kept and never sent)."""
    rng = np.random.default_rng(quant)
    n = 60
    s = FapSequence.empty(n)
    s.mask[:, 2:6] = True
    s.values[:, 2:6] = 200
    s.mask[20:40, 6:10] = True
    s.values[20:40, 6:10] = -rng.integers(50, 300, (20, 4))
    s.mask[40:, 2:4] = False
    s.mask[50:, 6:8] = True
    s.values[50:, 6:8] = rng.integers(-300, 300, (10, 2))
    _agree(encode(s, quant=quant, policy=policy))


def test_a_plane_start_code_before_a_p_plane_is_accepted():
    seq = _agree(START_CODE_BEFORE_P)
    assert seq.values[:, 2].tolist() == [100, 104]
    assert [bool(m) for m in seq.mask[:, 2]] == [True, True]


def test_intensity_64_is_decoded_as_the_formula_says_and_the_renderer_sees_63():
    seq = _agree(INTENSITY_64)
    assert seq.expression[0].tolist() == [5, 64, 0, 0, 0, 0]  # symbol 32 x fap_quant 2
    one = FapSequence.empty(1)
    one.mask[0, 1] = True
    one.expression[0] = [5, 63, 0, 0, 0, 0]
    assert encode(one, quant=2) == INTENSITY_64  # the reference quantiser rounds 63/2 half up
    assert encode(decode(INTENSITY_64), quant=2) == INTENSITY_64  # a decoded 64 encodes again
    lib = default_library()
    assert np.array_equal(blend_expression(lib, 5, 64, 0, 0), blend_expression(lib, 5, 63, 0, 0))
    assert np.array_equal(blend_viseme(lib, 3, 4, 64), blend_viseme(lib, 3, 4, 63))
    assert not np.array_equal(blend_expression(lib, 5, 62, 0, 0), blend_expression(lib, 5, 63, 0, 0))


@pytest.mark.parametrize("quant", [0, 1, 2, 3, 4, 5, 8, 16, 25, 31])
def test_every_top_level_decodes_as_symbol_times_q(quant):
    s = FapSequence.empty(3)
    s.mask[:, :2] = True
    s.viseme[:] = [[1, 2, 63, 0], [1, 2, 0, 1], [3, 2, 63, 0]]
    s.expression[:] = [[5, 63, 1, 63, 1, 0], [5, 0, 1, 62, 0, 1], [6, 63, 2, 63, 0, 0]]
    seq = _agree(encode(s, quant=quant, policy="plain"))
    q = quant or 1
    top = (63 + q // 2) // q * q
    assert seq.viseme[0, 2] == top and seq.expression[0, 1] == top and seq.expression[2, 3] == top
    assert np.abs(seq.expression[:, [1, 3]] - s.expression[:, [1, 3]]).max() <= q // 2
