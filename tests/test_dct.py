"""DCT segment mode end to end: error bounds at every quantiser, short segments, mask changes, gaps, group 1,
and hostile input (fuzzed) that must end in BitstreamError with a position."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from codec import bitstream
from codec.bitio import (
    FBA_OBJECT_PLANE_START_CODE,
    FBA_OBJECT_START_CODE,
    VISUAL_OBJECT_SEQUENCE_END_CODE,
    BitReader,
    BitWriter,
)
from codec.bitstream_syntax import CoderState, read_mask_section, read_plane_header
from codec.dct import auto as dct_auto
from codec.dct import stream as dct
from codec.dct.segments import boundaries, coded_frames, plan
from codec.dct.synthetic import synthetic
from codec.dct.tables import FAP_SCALE, SEGMENT_LENGTH, TABLES_STREAM_ID
from codec.dct.transform import error_bounds, steps
from codec.errors import BitstreamError, EncodeError
from codec.fapfile import read_fap
from codec.faps import FAPS, QP
from codec.sequence import FapSequence
from tests.conftest import xface_params


def decode_dct(data: bytes) -> FapSequence:
    """The product path: codec.bitstream's decoder, which hands coding_type-1 planes to codec.dct.stream (one frame per
    plane, so that frame-number gaps stay visible)."""
    return bitstream.decode(data, fill_skipped=False)


def assert_within_bounds(seq: FapSequence, out: FapSequence, index: int) -> None:
    """Every FAP of every segment within the documented max and RMS bounds of its segment length; frames left
    out as repeats show the frame before them (so their error is that frame's)."""
    held = np.searchsorted(out.frame_numbers, seq.frame_numbers, side="right") - 1
    assert (held >= 0).all() and np.array_equal(out.mask[held], seq.mask)
    assert set(out.frame_numbers.tolist()) <= set(seq.frame_numbers.tolist())
    vals = out.values[held]
    covered = np.zeros(len(seq), bool)
    for s in plan(seq, index):
        covered[s.start : s.start + s.n] = True
        if not len(s.faps):
            continue
        dc_step, ac_step = steps(index, QP[s.faps])
        err = (vals[s.start : s.start + s.n, s.faps] - seq.values[s.start : s.start + s.n, s.faps]).T
        for j in range(len(s.faps)):
            max_b, rms_b = error_bounds(s.n, float(dc_step[j]), float(ac_step[j]), tails_dropped=index > 0)
            e = err[j].astype(float)
            assert np.abs(e).max() <= max_b + 1e-9, (s.start, s.faps[j], index)
            assert np.sqrt((e**2).mean()) <= rms_b + 1e-9
    for t in np.nonzero(~covered)[0]:  # left out: a repeat of the frame before, shown as that frame
        assert t > 0 and np.array_equal(vals[t], vals[t - 1])
        assert np.array_equal(seq.values[t][seq.mask[t]], seq.values[t - 1][seq.mask[t]])


@pytest.mark.parametrize("quant", range(len(FAP_SCALE)))
def test_error_within_bound_at_every_quantiser_with_a_short_last_segment(quant):
    seq = synthetic("smooth", 3 * SEGMENT_LENGTH + 5, seed=quant)
    assert boundaries(seq, dct.DEFAULT_INTRA_PERIOD)[-1][1] == 5
    out = decode_dct(dct.encode(seq, scale_index=quant))
    assert len(out) == len(seq)
    assert_within_bounds(seq, out, quant)
    if quant == 0:
        assert np.array_equal(out.values[seq.mask], seq.values[seq.mask])


def test_short_segment_has_no_padding_artefacts():
    # a ramp cut after 3 frames: a 3-point transform codes it, and the decoded frames stay on the ramp
    seq = FapSequence.empty(SEGMENT_LENGTH + 3)
    seq.mask[:, 30] = True
    seq.values[:, 30] = 40 * np.arange(len(seq))
    out = decode_dct(dct.encode(seq, quant=1))
    tail = out.values[SEGMENT_LENGTH:, 30] - seq.values[SEGMENT_LENGTH:, 30]
    assert np.abs(tail).max() <= error_bounds(3, 6.0, 2.0, tails_dropped=True)[0]


def test_mask_changes_start_i_segments():
    seq = synthetic("speech", 70, seed=2)
    seq.mask[21:, 30] = True  # a FAP joins at frame 21
    seq.values[21:, 30] = 100
    seq.mask[40:, 3] = False  # another leaves at frame 40
    b = boundaries(seq, 10_000)
    starts = {s: intra for s, _n, intra, _skip in b}
    assert starts[0] and starts[21] and starts[40]
    assert not starts[16] and not starts[37]
    for quant in (0, 2, 9):
        out = decode_dct(dct.encode(seq, scale_index=quant, intra_period=10_000))
        assert_within_bounds(seq, out, quant)


def test_frame_gap_is_skipped_and_kept():
    seq = synthetic("smooth", 40, seed=1)  # no repeated frames: every frame is coded
    seq.frame_numbers = np.concatenate([np.arange(20), np.arange(27, 47)])
    out = decode_dct(dct.encode(seq, quant=1))
    assert np.array_equal(out.frame_numbers, seq.frame_numbers)
    assert_within_bounds(seq, out, dct.scale_index_for(1))


def test_dc_prediction_makes_p_segments_cheaper_than_i_segments():
    seq = synthetic("smooth", 8 * SEGMENT_LENGTH, seed=4)
    seq.values[:, seq.mask[0]] = 700 + np.arange(len(seq))[:, None] // 2  # large DC, small changes between segments
    all_intra = dct.encode(seq, quant=2, intra_period=1)
    mostly_p = dct.encode(seq, quant=2, intra_period=10_000)
    assert len(mostly_p) < 0.7 * len(all_intra)
    assert_within_bounds(seq, decode_dct(all_intra), dct.scale_index_for(2))
    assert_within_bounds(seq, decode_dct(mostly_p), dct.scale_index_for(2))


def test_group1_stays_predictive_inside_segments():
    seq = synthetic("speech", 37, seed=5)
    rng = np.random.default_rng(7)
    seq.mask[:, :2] = True
    seq.viseme[:, 0] = rng.integers(0, 15, 37)
    seq.viseme[:, 1] = rng.integers(0, 15, 37)
    seq.viseme[:, 2] = rng.integers(0, 64, 37)
    seq.viseme[::5, 3] = 1
    seq.expression[:, 0] = 3
    seq.expression[:, 1] = np.arange(37)
    seq.expression[:, 2] = 1
    seq.expression[:, 3] = 63 - np.arange(37)
    seq.expression[::7, 4] = 1
    out = decode_dct(dct.encode(seq, quant=1))
    assert np.array_equal(out.viseme, seq.viseme) and np.array_equal(out.expression, seq.expression)
    coarse = decode_dct(dct.encode(seq, quant=4))
    assert np.array_equal(coarse.viseme[:, [0, 1, 3]], seq.viseme[:, [0, 1, 3]])
    assert np.abs(coarse.viseme[:, 2] - seq.viseme[:, 2]).max() <= 2  # blend step 4 = group1_quant(scale 4)
    assert dct.group1_quant(dct.scale_index_for(4)) == 4 and dct.group1_quant(1) == 1 and dct.group1_quant(0) == 0


def test_start_codes_before_every_i_segment():
    seq = synthetic("smooth", 100, seed=1)
    data = dct.encode(seq, quant=3, start_codes=True, intra_period=32)
    n_intra = sum(s.intra for s in plan(seq, dct.scale_index_for(3), 32))
    assert n_intra == 4 and data.count(FBA_OBJECT_PLANE_START_CODE.to_bytes(4, "big")) == n_intra
    assert np.array_equal(decode_dct(data).values, decode_dct(dct.encode(seq, quant=3, intra_period=32)).values)


def test_stats_for_fba_info():
    seq = synthetic("smooth", 3 * SEGMENT_LENGTH + 2, seed=3)
    data = dct.encode(seq, quant=2, intra_period=32)
    br = BitReader(data)
    br.pos = 32
    st = CoderState()
    frames = []
    for _ in range(4):
        h = read_plane_header(br)
        frames += dct.decode_segment_planes(br, h, read_mask_section(br) if h.is_intra else None, st)
    assert [f.frame_number for f in frames] == list(range(50))
    assert br.start_code_next() == VISUAL_OBJECT_SEQUENCE_END_CODE
    state = dct.dct_state_of(st)
    lines = "\n".join(dct.describe(state, len(data) * 8))
    assert "4 (2 I, 2 P, 1 shorter than 16) for 50 frames" in lines
    assert "fap_quant 11 is a FAP_SCALE index here: AC step QP x 2, DC step 3x that" in lines
    used_groups = {FAPS[i].group for i in np.nonzero(seq.mask[0])[0]}
    assert {g + 1 for g, b in enumerate(state.group_bits) if b} == used_groups
    assert sum(state.group_bits) == state.block_bits + state.group1_bits
    assert "decodes only with FBA Studio" in lines and "not normative" in lines


def test_values_the_syntax_cannot_hold_are_refused_with_frame_and_field():
    seq = synthetic("smooth", 20)
    seq.mask[:, 0] = True
    seq.viseme[12, 0] = 15
    with pytest.raises(EncodeError, match="frame 12: viseme_select1"):
        dct.encode(seq, quant=1)
    with pytest.raises(EncodeError, match="no frames"):
        dct.encode(FapSequence.empty(0))


@pytest.mark.parametrize("path", xface_params())
def test_fixtures_round_trip_within_bounds(path):
    seq = read_fap(path)
    for quant in (1, 8):
        assert_within_bounds(seq, decode_dct(dct.encode(seq, quant=quant)), dct.scale_index_for(quant))


# --- hostile input --------------------------------------------------------------------------------------------
_VALID = dct.encode(synthetic("speech", 40, seed=8), quant=2)


def _mixed_stream() -> bytes:
    seq = FapSequence.empty(96)
    a = synthetic("smooth", 48, seed=8)
    seq.mask[:48], seq.values[:48] = a.mask, a.values
    seq.mask[48:, 2:10] = True
    seq.values[48:, 2:10] = np.random.default_rng(1).integers(-200, 200, (48, 8))
    c = dct_auto.choose(seq, quant=2, chunk_frames=48)
    assert c.mode == "chunks" and c.chunk_modes == ["dct", "predictive"]
    return c.data


_MIXED = _mixed_stream()


def _decode_or_bitstream_error(data: bytes) -> None:
    """Decodes, or raises BitstreamError at an offset in the stream: 0 <= bit <= its length (the length itself
    where the stream ends too soon)."""
    try:
        decode_dct(data)
    except BitstreamError as e:
        assert e.bit is not None and 0 <= e.bit <= len(data) * 8, (e.bit, len(data) * 8, str(e))


def _flipped(data: bytes, bits: list[int]) -> bytes:
    buf = bytearray(data)
    for bit in bits:
        buf[bit >> 3] ^= 0x80 >> (bit & 7)
    return bytes(buf)


# derandomised (issue 15): the same examples on every run; every counterexample found becomes an @example
@settings(max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(flips=st.lists(st.integers(32, len(_VALID) * 8 - 1), min_size=1, max_size=4), cut=st.integers(4, len(_VALID)))
def test_fuzz_flipped_and_cut_streams(flips, cut):
    _decode_or_bitstream_error(_flipped(_VALID, flips)[:cut])


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(flips=st.lists(st.integers(32, len(_MIXED) * 8 - 1), min_size=1, max_size=3))
@example(flips=[5494])
def test_fuzz_streams_that_switch_modes(flips):
    _decode_or_bitstream_error(_flipped(_MIXED, flips))


def test_flipping_bit_5494_of_the_mixed_stream_reports_an_offset_inside_it():
    """Issue 15's counterexample: the flip makes the last P-FAP segment run into the end of the stream, where a
    'stuffing bit' of the zero padding was reported at bit 5630 of a 5608-bit stream (codec.arith)."""
    assert len(_MIXED) * 8 == 5608
    with pytest.raises(BitstreamError) as e:
        decode_dct(_flipped(_MIXED, [5494]))
    assert 0 <= e.value.bit < 5608
    assert "end of stream" in str(e.value)


def test_no_single_bit_flip_reports_an_offset_outside_the_stream():
    for bit in range(32, len(_MIXED) * 8, 3):
        _decode_or_bitstream_error(_flipped(_MIXED, [bit]))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.binary(min_size=0, max_size=200))
def test_fuzz_random_bytes_after_the_start_code(tail):
    _decode_or_bitstream_error(FBA_OBJECT_START_CODE.to_bytes(4, "big") + tail)


def test_every_truncation_is_a_bitstream_error():
    for cut in range(4, len(_VALID) - 4):
        with pytest.raises(BitstreamError):
            decode_dct(_VALID[:cut])


# --- mode dispatch and auto -------------------------------------------------------------------------------------
def test_bitstream_encode_dispatches_dct_mode():
    seq = synthetic("blinks", 30, seed=2)
    assert bitstream.encode(seq, quant=2, mode="dct") == dct.encode(seq, quant=2)
    assert bitstream.stream_stats(bitstream.encode(seq, quant=2, mode="dct")).frames == 30


def test_quant_means_the_same_step_in_both_modes():
    assert [dct.scale_index_for(q) for q in (0, 1, 2, 4, 8, 9, 31)] == [0, 7, 11, 15, 19, 19, 26]
    for q in (1, 2, 4, 8):
        assert FAP_SCALE[dct.scale_index_for(q)] == q


@pytest.mark.parametrize("kind", ["smooth", "speech"])
@pytest.mark.parametrize("quant", [1, 4])
def test_auto_takes_the_smaller_stream_at_no_larger_error(kind, quant):
    seq = synthetic(kind, 120, seed=6)
    c = dct_auto.choose(seq, quant=quant)
    pred = bitstream.encode(seq, quant=quant, mode="predictive")
    assert c.predictive_bits == len(pred) * 8
    assert c.dct_rms <= c.predictive_rms
    out = decode_dct(c.data)
    assert dct_auto.normalised_rms(seq, out) <= c.predictive_rms + 1e-12
    assert len(c.data) * 8 <= min(c.predictive_bits, c.dct_bits)
    assert bitstream.encode(seq, quant=quant, mode="auto") == c.data
    assert c.mode in c.summary()


def test_auto_keeps_predictive_when_dct_cannot_win():
    # white noise: no energy compaction, DCT needs more bits for the same error
    rng = np.random.default_rng(0)
    seq = FapSequence.empty(64)
    seq.mask[:, 2:18] = True
    seq.values[:, 2:18] = rng.integers(-300, 300, (64, 16))
    c = dct_auto.choose(seq, quant=2)
    assert c.mode == "predictive" and c.data == bitstream.encode(seq, quant=2)


def test_resync_after_damage_recovers_at_the_next_i_segment():
    seq = synthetic("smooth", 128, seed=3)
    data = bytearray(dct.encode(seq, quant=2, intra_period=32, start_codes=True))
    codes = [i for i in range(len(data) - 3) if data[i : i + 4] == FBA_OBJECT_PLANE_START_CODE.to_bytes(4, "big")]
    data[codes[1] + 4] = 0x80  # the second I-segment's header: is_intra 1, fba_paramset_mask 0 (corrupt)
    res = bitstream.decode_full(bytes(data), resync=True)
    out = res.sequence
    assert len(res.events) == 1 and res.events[0].resumed_at == codes[2] * 8
    assert (np.diff(out.frame_numbers) > 0).all()  # numbering goes on from the frames decoded so far
    m = seq.mask[0]
    assert np.array_equal(out.values[-64:][:, m], decode_dct(bytes(dct.encode(seq, quant=2, intra_period=32)))
                          .values[64:][:, m])  # the last two 32-frame groups decode exactly as undamaged


def test_default_intra_spacing_follows_start_codes():
    seq = synthetic("smooth", 130, seed=2)
    i_without = sum(s.intra for s in plan(seq, 7, dct.intra_period_for(None, False)))
    i_with = sum(s.intra for s in plan(seq, 7, dct.intra_period_for(None, True)))
    assert i_without == 1 and i_with == 3  # frames 0, 64, 128
    with pytest.raises(EncodeError, match="intra period"):
        dct.encode(seq, intra_period=0)


def test_tail_dropping_saves_bits_and_only_drops_small_trailing_ones():
    seq = synthetic("smooth", 200, seed=9)
    plain = plan(seq, 9, rdo=False)
    tuned = plan(seq, 9)
    dropped = 0
    for a, b in zip(plain, tuned):
        diff = a.levels != b.levels
        assert (np.abs(a.levels[diff]) == 1).all() and (b.levels[diff] == 0).all()
        for j in range(len(a.faps)):
            nz = np.nonzero(b.levels[j, 1:])[0]
            last = nz[-1] + 1 if len(nz) else 0
            assert not diff[j, : last + 1].any()  # only after the last kept level
        dropped += diff.sum()
    assert dropped > 20

    def block_bits(segments):
        bw = BitWriter()
        for sg in segments:
            dct.write_blocks(bw, sg)
        return bw.bit_length

    assert block_bits(tuned) < 0.97 * block_bits(plain)
    assert_within_bounds(seq, decode_dct(dct.encode(seq, scale_index=9)), 9)
    assert dct_auto.planned_rms(seq, tuned) > dct_auto.planned_rms(seq, plain)  # it trades a little error for bits
    assert plan(seq, 0)[0].levels.tolist() == plan(seq, 0, rdo=False)[0].levels.tolist()  # never when lossless


def test_a_stream_names_its_tables_and_other_tables_are_refused():
    seq = synthetic("smooth", 20, seed=1)
    data = dct.encode(seq, quant=1)
    br = BitReader(data)
    br.pos = 32
    read_plane_header(br)
    read_mask_section(br)
    at = br.pos
    assert br.read(4) == TABLES_STREAM_ID
    bad = bytearray(data)
    for bit in (at + 2, at + 3):  # tables id 0001 -> 0010
        bad[bit >> 3] ^= 0x80 >> (bit & 7)
    with pytest.raises(BitstreamError) as e:
        decode_dct(bytes(bad))
    assert e.value.field == "dct_tables_id" and e.value.bit == at and "table set 1" in str(e.value)


@st.composite
def sequences(draw):
    n = draw(st.integers(1, 70))
    seq = FapSequence.empty(n)
    faps = draw(st.lists(st.integers(2, 67), min_size=1, max_size=6, unique=True))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    for f in faps:
        walk = np.cumsum(rng.normal(0, 20, n)) * QP[f]
        seq.values[:, f] = np.rint(walk).astype(np.int64)
        seq.mask[:, f] = True
    for cut in draw(st.lists(st.integers(1, max(1, n - 1)), max_size=3)):
        if cut < n:
            seq.mask[cut:, faps[0]] = not seq.mask[cut, faps[0]]  # mask changes
    gaps = draw(st.lists(st.integers(0, 3), min_size=n, max_size=n))
    seq.frame_numbers = np.cumsum(np.array(gaps) * (rng.random(n) < 0.1) + 1) - 1
    return seq


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(seq=sequences(), index=st.integers(0, len(FAP_SCALE) - 1), period=st.sampled_from([None, 16, 40]))
def test_random_sequences_with_mask_changes_and_gaps_stay_within_bounds(seq, index, period):
    data = dct.encode(seq, scale_index=index, intra_period=period)
    assert_within_bounds(seq, decode_dct(data), index)


def test_a_sequence_may_start_after_frame_zero():
    seq = synthetic("smooth", 20, seed=1)
    seq.frame_numbers = np.arange(5, 25)
    out = decode_dct(dct.encode(seq, quant=1))
    assert np.array_equal(out.frame_numbers, seq.frame_numbers)
    seq.frame_numbers = np.arange(-1, 19)
    with pytest.raises(EncodeError, match="negative"):
        dct.encode(seq)
    seq.frame_numbers = np.r_[0, 0, np.arange(2, 20)]
    with pytest.raises(EncodeError, match="frame index 1 has number 0 after 0"):
        dct.encode(seq)


def _smooth_then_noise(gap: int = 0) -> FapSequence:
    """Smooth motion, then white noise on other FAPs (no energy compaction: predictive mode's ground)."""
    a = synthetic("smooth", 192, 5)
    seq = FapSequence.empty(384)
    seq.mask[:192], seq.values[:192] = a.mask, a.values
    seq.mask[192:, 2:18] = True
    seq.values[192:, 2:18] = np.random.default_rng(0).integers(-300, 300, (192, 16))
    seq.frame_numbers = np.r_[np.arange(192), np.arange(192, 384) + gap]
    return seq


@pytest.mark.parametrize("quant", [1, 4])
def test_auto_per_chunk_mixes_modes_and_beats_both(quant):
    seq = _smooth_then_noise(gap=7)
    c = dct_auto.choose(seq, quant=quant)
    assert c.mode == "chunks" and "dct" in c.chunk_modes and "predictive" in c.chunk_modes
    assert len(c.data) * 8 < min(c.predictive_bits, c.dct_bits)
    out = bitstream.decode(c.data)  # predictive chunks skip frames: filled, one frame per frame number
    assert np.array_equal(out.frame_numbers, np.arange(seq.frame_numbers[-1] + 1))
    assert np.array_equal(out.mask[seq.frame_numbers], seq.mask)  # the gap of 7 frames survives the join
    assert dct_auto.normalised_rms(seq, out) <= c.predictive_rms + 1e-12
    info = bitstream.stream_stats(c.data)
    assert info.mode == "mixed"


def test_auto_with_start_codes_decides_per_sequence():
    c = dct_auto.choose(_smooth_then_noise(), quant=2, start_codes=True)
    assert c.mode in ("dct", "predictive") and c.chunk_modes is None
    assert bitstream.decode_full(c.data, resync=True).events == []


def test_auto_keeps_the_viseme_step_of_the_requested_quantiser():
    seq = synthetic("smooth", 64, seed=2)
    seq.mask[:, 0] = True
    seq.viseme[:, 0] = 3
    seq.viseme[:, 2] = np.arange(64) % 64
    c = dct_auto.choose(seq, quant=1)
    out = bitstream.decode(c.data)
    assert np.array_equal(out.viseme[:, 2], seq.viseme[:, 2])  # blend step 1, as predictive at quant 1


def test_interpolate_flags_of_mask_type_2_survive():
    seq = synthetic("smooth", 40, seed=3)
    seq.mask[:, 30:38] = False
    seq.mask[:, 30] = True  # group 4 partly sent ...
    seq.interpolate[:, 31:38] = True  # ... the rest to be interpolated by the decoder (mask type 2)
    out = decode_dct(dct.encode(seq, quant=2))
    assert np.array_equal(out.interpolate[:, 30:38], seq.interpolate[:, 30:38])
    assert not out.interpolate[:, :30].any()


def test_runs_of_repeated_frames_are_skipped_and_held():
    seq = synthetic("smooth", 60, seed=4)
    seq.values[20:45] = seq.values[19]  # a held pose: frames 20..44 repeat frame 19
    seq.values[50:53] = seq.values[49]  # a short hold stays coded
    coded = coded_frames(seq)
    assert not coded[20:45].any() and coded[45] and coded[50:53].all() and coded[-1]
    starts = [b[0] for b in boundaries(seq, 10**6)]
    assert 45 in starts and boundaries(seq, 10**6)[starts.index(45)][3] == 25
    data = dct.encode(seq, quant=1)
    out = decode_dct(data)
    assert len(out) == 60 - 25 and 20 not in out.frame_numbers
    assert_within_bounds(seq, out, dct.scale_index_for(1))
    filled = bitstream.decode(data)  # the default: skipped frames held
    assert len(filled) == 60 and np.array_equal(filled.values[20:45], np.repeat(filled.values[19:20], 25, 0))
    assert len(data) < len(dct.encode(seq.slice(0, 20), quant=1)) + len(dct.encode(seq.slice(45, 60), quant=1))


def test_a_held_last_frame_is_still_coded():
    seq = synthetic("smooth", 40, seed=4)
    seq.values[20:] = seq.values[19]
    out = decode_dct(dct.encode(seq, quant=2))
    assert out.frame_numbers[-1] == 39 and 38 not in out.frame_numbers


def test_command_line_encode_info_decode(tmp_path, capsys):
    from codec.fapfile import write_fap  # noqa: PLC0415
    from muscles.cli.main import run  # noqa: PLC0415

    seq = synthetic("smooth", 50, seed=7)
    src, fba, back = tmp_path / "in.fap", tmp_path / "out.fba", tmp_path / "back.fap"
    write_fap(seq, src)
    assert run(["encode", str(src), str(fba), "--mode", "dct", "--quant", "2"]) == 0
    assert fba.read_bytes() == dct.encode(read_fap(src), quant=2)
    capsys.readouterr()
    assert run(["info", str(fba)]) == 0
    info = capsys.readouterr().out
    assert "dct mode" in info and dct.NOT_NORMATIVE in info and "4 (1 I, 3 P, 1 shorter than 16)" in info
    assert run(["decode", str(fba), str(back)]) == 0
    assert_within_bounds(read_fap(src), read_fap(back), dct.scale_index_for(2))
    assert run(["encode", str(src), str(fba), "--mode", "auto", "--quant", "2"]) == 0
    assert fba.read_bytes() == dct_auto.choose(read_fap(src), quant=2).data
