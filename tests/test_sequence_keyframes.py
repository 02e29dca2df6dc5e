"""The Qt-free keyframe model: interpolation per key, key edits, conversions to and from FapSequence."""

from __future__ import annotations

import json

import numpy as np
import pytest

from codec.fapfile import read_fap
from codec.faps import fap
from muscles.keyframes import Key, KeyframeError, KeyTrack
from tests.conftest import xface_params

JAW = fap("open_jaw").index  # FAP 3
BROW = fap("raise_l_i_eyebrow").index


def pose(**faps: int) -> np.ndarray:
    v = np.zeros(68, np.int64)
    for name, val in faps.items():
        v[fap(name).index] = val
    return v


def test_keys_at_0_and_10_interpolate_linearly_at_5():
    t = KeyTrack(20)
    t.record(0, pose(open_jaw=0, raise_l_i_eyebrow=100))
    t.record(10, pose(open_jaw=400, raise_l_i_eyebrow=-100))
    seq = t.to_sequence()
    assert seq.values[5, JAW] == 200
    assert seq.values[5, BROW] == 0
    assert seq.values[2, JAW] == 80
    # after the last key the value holds
    assert seq.values[15, JAW] == 400
    assert seq.mask[5, JAW] and seq.mask[5, BROW]


def test_smooth_key_eases_in_and_out_without_overshoot():
    t = KeyTrack(11)
    t.record(0, pose(open_jaw=0), interp="smooth")
    t.record(10, pose(open_jaw=1000))
    seq = t.to_sequence()
    jaw = seq.values[:, JAW]
    assert jaw[5] == 500  # symmetric
    assert jaw[1] < 100  # eases in: slower than linear near the key
    assert jaw[1] == round(1000 * (3 * 0.01 - 2 * 0.001))  # the smoothstep between two keys
    assert np.all(np.diff(jaw) >= 0)


def test_interpolation_is_chosen_per_key():
    t = KeyTrack(21)
    t.record(0, pose(open_jaw=0), interp="smooth")
    t.record(10, pose(open_jaw=1000), interp="linear")
    t.record(20, pose(open_jaw=0))
    jaw = t.to_sequence().values[:, JAW]
    # 0..10 smooth (monotone cubic: at the peak key the tangent is 0), 10..20 linear
    assert jaw[2] < 200
    assert jaw[15] == 500
    assert jaw.max() == 1000  # never overshoots the peak key


def test_monotone_smooth_through_several_keys_stays_within_keys():
    t = KeyTrack(31)
    for f, v in ((0, 0), (10, 300), (20, 320), (30, 1000)):
        t.record(f, pose(open_jaw=v), interp="smooth")
    jaw = t.to_sequence().values[:, JAW]
    assert np.all(np.diff(jaw) >= 0)
    assert jaw[10] == 300 and jaw[20] == 320


def test_move_several_keys_and_refuse_collisions():
    t = KeyTrack(40)
    for f in (0, 5, 10, 20):
        t.record(f, pose(open_jaw=f * 10))
    assert t.move([5, 10], 3) == [8, 13]
    assert t.frames == [0, 8, 13, 20]
    assert t[13].values[JAW] == 100
    # shifting right by one moves keys into each other's old places: allowed
    t.move([8, 13], 5)
    assert t.frames == [0, 13, 18, 20]
    with pytest.raises(KeyframeError, match="land on the key at frame 20"):
        t.move([18], 2)
    with pytest.raises(KeyframeError, match="before 0"):
        t.move([0, 13], -1)
    assert t.frames == [0, 13, 18, 20]  # a refused move changes nothing


def test_delete_and_missing_key_errors_name_the_frame():
    t = KeyTrack(10)
    t.record(3, pose(open_jaw=10))
    t.delete(3)
    assert len(t) == 0
    with pytest.raises(KeyframeError, match="no key at frame 3"):
        t.delete(3)


def test_set_value_transmits_the_fap_and_refuses_high_level():
    t = KeyTrack(10)
    t.record(0, pose(open_jaw=10))
    old = t.set_value(0, 31, 55)
    assert old == (0, False)
    assert t[0].mask[30] and t[0].values[30] == 55
    with pytest.raises(KeyframeError, match="not a low-level FAP"):
        t.set_value(0, 2, 1)


def test_unsent_fap_holds_the_previous_key_value():
    t = KeyTrack(21)
    m0 = np.zeros(68, bool)
    m0[JAW] = True
    t.put(Key(0, pose(open_jaw=300), m0))
    m1 = np.zeros(68, bool)
    m1[BROW] = True
    t.put(Key(10, pose(raise_l_i_eyebrow=50), m1))
    seq = t.to_sequence()
    assert seq.values[10, JAW] == 300  # held, as a decoder would
    assert seq.values[5, BROW] == 25


def test_viseme_blend_interpolates_when_selects_agree_and_def_only_on_keys():
    t = KeyTrack(11)
    t.record(0, pose(), viseme=[2, 10, 63, 1])
    t.record(10, pose(), viseme=[2, 10, 0, 0])
    seq = t.to_sequence()
    assert seq.mask[:, 0].all()
    assert seq.viseme[5, 2] == 32  # 63 -> 0 halfway (31.5 rounds to even 32)
    assert seq.viseme[0, 3] == 1 and seq.viseme[5, 3] == 0


@pytest.mark.parametrize("path", xface_params())
def test_fixture_round_trips_through_a_track(path):
    seq = read_fap(path)
    track = KeyTrack.from_sequence(seq)
    assert len(track) == len(seq)
    back = track.to_sequence()
    assert back.equals(seq)


def test_dict_round_trip_and_validation_messages():
    t = KeyTrack(30, fps="29.97", name="test")
    t.record(0, pose(open_jaw=10), expression=[1, 63, 0, 0, 0, 0], interp="smooth")
    t.record(12, pose(open_jaw=-4))
    d = json.loads(json.dumps(t.to_dict()))
    u = KeyTrack.from_dict(d)
    assert u.to_sequence().equals(t.to_sequence())
    assert u[0].interp == "smooth"
    d["keys"][1]["faps"]["3"] = "x"
    with pytest.raises(KeyframeError, match=r"track: keys\[1\].faps\['3'\]"):
        KeyTrack.from_dict(d)
    with pytest.raises(KeyframeError, match="unsupported version 9"):
        KeyTrack.from_dict({**t.to_dict(), "version": 9})


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

keys_strategy = st.dictionaries(
    st.integers(0, 60), st.tuples(st.integers(-1000, 1000), st.sampled_from(["linear", "smooth", "step"])),
    min_size=1, max_size=8,
)


@settings(max_examples=60, deadline=None)
@given(keys_strategy)
def test_any_keys_are_hit_exactly_and_spans_stay_between_their_keys(keys):
    t = KeyTrack(61)
    for f, (v, interp) in keys.items():
        t.record(f, pose(open_jaw=v), interp=interp)
    jaw = t.to_sequence().values[:, JAW]
    frames = sorted(keys)
    for f in frames:
        assert jaw[f] == keys[f][0]
    for a, b in zip(frames, frames[1:]):
        lo, hi = sorted((keys[a][0], keys[b][0]))
        span = jaw[a : b + 1]
        assert span.min() >= lo and span.max() <= hi  # linear and monotone-cubic spans never overshoot
        if keys[a][0] <= keys[b][0]:
            assert np.all(np.diff(span) >= 0)
        else:
            assert np.all(np.diff(span) <= 0)
    assert np.all(jaw[: frames[0]] == keys[frames[0]][0]) and np.all(jaw[frames[-1] :] == keys[frames[-1]][0])


@settings(max_examples=40, deadline=None)
@given(keys_strategy, st.integers(-5, 5))
def test_moving_all_keys_shifts_the_animation(keys, delta):
    t = KeyTrack(80)
    for f, (v, interp) in keys.items():
        t.record(f + 10, pose(open_jaw=v), interp=interp)
    before = t.to_sequence(80).values[:, JAW]
    t.move(t.frames, delta)
    after = t.to_sequence(80).values[:, JAW]
    lo, hi = min(keys) + 10, max(keys) + 10
    assert np.array_equal(after[lo + delta : hi + delta + 1], before[lo : hi + 1])


def test_step_key_holds_until_the_next_key():
    t = KeyTrack(11)
    t.record(0, pose(open_jaw=100), viseme=[2, 10, 63, 0], interp="step")
    t.record(10, pose(open_jaw=500), viseme=[2, 10, 0, 0])
    seq = t.to_sequence()
    assert list(seq.values[:10, JAW]) == [100] * 10 and seq.values[10, JAW] == 500
    assert np.all(seq.viseme[:10, 2] == 63)


def test_a_fap_file_with_skipped_frames_holds_them_as_a_decoder_does():
    from codec.fapfile import parse_fap

    text = "2.1 gaps 25 3\n" + "".join(
        "0 0 1" + " 0" * 65 + f"\n{n} {v}\n" for n, v in ((0, 100), (4, 500), (5, 600))
    )
    seq = parse_fap(text)
    t = KeyTrack.from_sequence(seq)
    assert t[0].interp == "step" and t[4].interp == "linear"
    assert list(t.to_sequence().values[:, JAW]) == [100, 100, 100, 100, 500, 600]
    try:
        from codec.bitstream import fill_skipped
    except ImportError:
        return
    assert np.array_equal(t.to_sequence().values[:, JAW], fill_skipped(seq).held().values[:, JAW])


def test_viseme_and_expression_keys_cross_fade_instead_of_popping():
    t = KeyTrack(21, 25)
    z = np.zeros(68, np.int64)
    t.record(0, z)
    t.record(10, z, viseme=[3, 0, 63, 0], expression=[1, 63, 0, 0, 0, 0])
    t.record(20, z, viseme=[5, 0, 63, 0], expression=[2, 63, 0, 0, 0, 0])
    seq = t.to_sequence()
    assert list(seq.viseme[5, :3]) == [3, 0, 32] and list(seq.expression[5, :4]) == [1, 32, 0, 0]  # none -> 3/joy
    blend = seq.viseme[:11, 2]
    assert (np.diff(blend) >= 0).all() and blend[0] == 0 and blend[10] == 63  # a ramp, not a jump at the key
    assert sorted([tuple(seq.viseme[15, :2])]) == [(3, 5)] and seq.viseme[15, 2] == 32  # 3 -> 5 half way
    e = seq.expression[15]
    assert {(int(e[0]), int(e[1])), (int(e[2]), int(e[3]))} == {(1, 32), (2, 32)}  # joy -> sadness
