"""A stream written field by field from spec 5.2-5.7, with its arithmetic bits worked out by hand.

Three frames, fap_quant 31, only open_jaw (FAP 3, QP 4, so qstep 124) sent: values 124, 124, 0.
I-plane ranges: max code 1 (1 level: 60 // 31), min code 0, so I levels 0..1 (2 symbols).
P ranges: max code 0, min code 1, so P levels -1..0 (2 symbols, symbol = level + 1).

Arithmetic segments (spec 5.7, top 65535, q1 16384, q2 32768, q3 49152):
* I: symbol 1 of a fresh 2-symbol model (cumul 2,1,0): high = -1 + 65536*1/2 = 32767, low = 0; high < q2 emits
  '0' and rescales to 0..65535; the flush (pending 1, low < q1) emits '0' then '1'. Bits: 001.
* P1: level 0, symbol 1 of a fresh 2-symbol inter model: the same numbers, bits 001; the model becomes
  freq (1, 2), cumul (3, 2, 0).
* P2: level -1, symbol 0: high = -1 + 65536*3/3 = 65535, low = 65536*2/3 = 43690; low >= q2 emits '1'
  (low 10922, high 32767, rescaled 21844, 65535); nothing more; flush: low >= q1 emits '1' then '0'. Bits: 110.
"""

import numpy as np

from codec.bitio import BitWriter
from codec.bitstream import decode, encode
from codec.sequence import FapSequence


def _hand_stream() -> bytes:
    w = BitWriter()
    w.write(0x000001BA, 32)  # fba_object_start_code
    # I-plane header: is_intra, fba_paramset_mask=01, is_frame_rate, frame_rate 25, seconds 0, offset 0,
    # is_time_code 0, skip_frames 0
    w.write_bits_str("1 01 1 00011001 0000 0 0 0")
    w.write_bits_str("11111")  # fap_quant 31
    w.write_bits_str("1 00")  # group 1: marker, mask type 0
    w.write_bits_str("1 01 1000000000000000")  # group 2: marker, type 1, open_jaw only
    for _ in range(8):
        w.write_bits_str("1 00")  # groups 3..10: marker, type 0
    w.write_bits_str("0 0")  # fba_suggested_gender, fba_object_coding_type 0 (predictive)
    w.write_bits_str("1 1 1 1")  # is_i_new_max, is_i_new_min, is_p_new_max, is_p_new_min
    # each range: marker before FAP 3, its 5-bit code, then the markers before the 5th, 9th, 13th FAP of group 2
    # and before the 1st, 5th, 9th ... FAP of groups 3..10 (3+2+1+2+1+3+1+1 = 14 markers): 1+5+3+14 bits
    tail = "111" + "1" * 14
    w.write_bits_str("1 00001" + tail)  # i max code 1
    w.write_bits_str("1 00000" + tail)  # i min code 0
    w.write_bits_str("1 00000" + tail)  # p max code 0
    w.write_bits_str("1 00001" + tail)  # p min code 1
    w.write_bits_str("001")  # I-FAPs: open_jaw level 1
    w.write_bits_str("0 01 0")  # P-plane header: is_intra 0, paramset 01, skip_frames 0
    w.write_bits_str("001")  # P-FAPs: level 0
    w.write_bits_str("0 01 0")
    w.write_bits_str("110")  # P-FAPs: level -1
    w.next_start_code()
    w.write(0x000001B1, 32)  # visual_object_sequence_end_code
    return w.getvalue()


def _intended() -> FapSequence:
    seq = FapSequence.empty(3, fps=25)
    seq.mask[:, 2] = True
    seq.values[:, 2] = [124, 124, 0]
    return seq


def test_hand_built_stream_decodes_to_the_intended_values():
    out = decode(_hand_stream())
    assert out.equals(_intended())
    assert np.array_equal(out.frame_numbers, [0, 1, 2])
    assert out.fps == 25


def test_encoder_reproduces_the_hand_built_stream_bit_for_bit():
    assert encode(_intended(), quant=31, policy="plain") == _hand_stream()


def _ref_segment(sizes: list[int], symbols: list[int]) -> str:
    """Bits of one intra segment from the literal spec 5.7 coder of tests/test_arith.py."""
    from tests.test_arith import reference_encode

    return reference_encode([[n - k for k in range(n + 1)] for n in sizes], symbols, adapt=False)


def test_hand_built_viseme_and_expression_plane():
    """One I-plane, fap_quant 31, only FAPs 1 and 2 sent (group 1 mask type 3): spec 5.6 alphabets are
    viseme (15, 15, blend 0..2) and expression (7, blend 0..2, 7, blend 0..2) at fap_quant 31
    (floor((63 + 15) / 31) = 2), each segment followed by its raw bits."""
    w = BitWriter()
    w.write(0x000001BA, 32)
    w.write_bits_str("1 01 1 00011001 0000 0 0 0")  # I-plane header, 25 fps
    w.write_bits_str("11111")  # fap_quant 31
    w.write_bits_str("1 11")  # group 1: mask type 3 (both sent)
    for _ in range(9):
        w.write_bits_str("1 00")
    w.write_bits_str("0 0")  # gender, coding type
    w.write_bits_str("1 1 1 1")  # new ranges: no FAP 3..68 masked, so only the markers
    for _ in range(4):
        w.write_bits_str("1" * 18)  # 4+3+2+1+2+1+3+1+1 markers
    w.write_bits_str(_ref_segment([15, 15, 3], [9, 4, 2]))  # viseme 9 (RR), 4 (DD), blend level 2 = 62
    w.write_bits_str("1")  # viseme_def
    w.write_bits_str(_ref_segment([7, 3, 7, 3], [1, 1, 6, 2]))  # joy at 31, surprise at 62
    w.write_bits_str("0 1")  # init_face, expression_def
    w.write_bits_str("01")  # the (empty) FAP 3..68 segment, decision 3
    w.next_start_code()
    w.write(0x000001B1, 32)
    data = w.getvalue()

    seq = FapSequence.empty(1, fps=25)
    seq.mask[0, :2] = True
    seq.viseme[0] = [9, 4, 62, 1]
    seq.expression[0] = [1, 31, 6, 62, 0, 1]
    out = decode(data)
    assert out.equals(seq)
    assert encode(seq, quant=31, policy="plain") == data
