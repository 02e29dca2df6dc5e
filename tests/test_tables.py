"""The standard's tables: FAPs, groups, feature points, FAPU, visemes and expressions."""

import numpy as np
import pytest

from codec.faps import FAPS, GROUP_BOUNDS, GROUPS, I_RANGE, QP, fap, fap_name, fap_number, group_of, twin
from codec.fapu import Fapu, FapuError
from codec.fdp import FEATURE_POINT_IDS, FEATURE_POINTS, feature_point, sort_key
from codec.highlevel import EXPRESSIONS, VISEMES, expression, viseme


def test_68_faps_numbered_in_order():
    assert [f.number for f in FAPS] == list(range(1, 69))
    assert len({f.name for f in FAPS}) == 68


def test_open_jaw_row():
    f = fap("open_jaw")
    assert f.number == 3 and f.unit == "MNS" and f.feature_point == "2.1" and f.qp == 4
    assert not f.bidirectional
    np.testing.assert_array_equal(f.direction, [0, -1, 0])  # moves 2.1 down
    assert f.min_value == 0 and f.max_value == 1080 * 4


def test_eyelid_is_irisd_and_head_is_au():
    assert fap(19).name == "close_t_l_eyelid" and fap(19).unit == "IRISD"
    for n in (48, 49, 50):
        assert fap(n).unit == "AU" and fap(n).qp == 170 and fap(n).is_rotation


def test_names_both_ways():
    assert fap_number("open_jaw") == 3 and fap_name(3) == "open_jaw"
    assert fap("3") is fap(3)
    assert fap("stretch_l_corner").number == 6  # BIFS spelling
    with pytest.raises(KeyError, match="no FAP named"):
        fap("open_mouth")
    with pytest.raises(KeyError, match="1..68"):
        fap(69)


def test_directions_are_unit_vectors_in_standard_axes():
    assert np.allclose(fap("stretch_l_cornerlip").direction, [1, 0, 0])  # +x = the face's own left
    assert np.allclose(fap("stretch_r_cornerlip").direction, [-1, 0, 0])
    assert np.allclose(fap("push_b_lip").direction, [0, 0, 1])
    for f in FAPS[2:]:
        n = np.linalg.norm(f.direction)
        assert n == pytest.approx(1.0) or f.direction_name in ("growing", "concave upward")


def test_uncertainty_notes_kept_with_values():
    assert "uncertain" in fap("lift_l_cheek").notes
    assert "na" in fap("yaw_l_eyeball").notes
    assert "Xface" in fap(19).notes


def test_groups_cover_all_faps_once():
    assert len(GROUPS) == 10
    assert [g.size for g in GROUPS] == [2, 16, 12, 8, 4, 5, 3, 10, 4, 4]
    assert GROUP_BOUNDS == (0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 68)
    assert group_of(31).title == "eyebrow"


def test_twins():
    assert twin(31) == 32 and twin(32) == 31
    assert twin(53) == 54 and twin(8) == 9
    assert twin(3) is None and twin(48) is None
    for f in FAPS:
        t = twin(f.number)
        if t is not None:
            assert twin(t) == f.number and fap(t).unit == f.unit


def test_per_fap_arrays():
    assert QP[2] == 4 and QP[47] == 170 and I_RANGE[4] == 1860


def test_84_feature_points():
    assert len(FEATURE_POINTS) == 84
    assert FEATURE_POINT_IDS[0] == "2.1" and FEATURE_POINT_IDS[-1] == "11.6"
    sizes = {}
    for p in FEATURE_POINTS:
        sizes[p.group] = sizes.get(p.group, 0) + 1
    assert sizes == {2: 14, 3: 14, 4: 6, 5: 4, 6: 4, 7: 1, 8: 10, 9: 15, 10: 10, 11: 6}
    assert feature_point("9.15").verified and not feature_point("3.7").verified
    assert sorted(["2.10", "2.2", "11.1"], key=sort_key) == ["2.2", "2.10", "11.1"]


def _hand_made_points():
    return {
        "3.5": (31.0, 0.0, 10.0),
        "3.6": (-31.0, 0.0, 10.0),
        "9.15": (0.0, -48.0, 20.0),
        "2.2": (0.0, -78.0, 12.0),
        "8.3": (26.0, -78.0, 8.0),
        "8.4": (-26.0, -78.0, 8.0),
        "3.1": (31.0, 5.85, 12.0),
        "3.3": (31.0, -5.85, 12.0),
    }


def test_fapu_from_hand_made_points():
    u = Fapu.from_feature_points(_hand_made_points())
    assert u.ES == pytest.approx(62 / 1024)
    assert u.ENS == pytest.approx(48 / 1024)
    assert u.MNS == pytest.approx(30 / 1024)
    assert u.MW == pytest.approx(52 / 1024)
    assert u.IRISD == pytest.approx(11.7 / 1024)
    assert u.AU == 1e-5
    per = u.per_fap()
    assert per[0] == 0 and per[2] == pytest.approx(u.MNS) and per[47] == 1e-5


def test_fapu_errors_name_points():
    pts = _hand_made_points()
    del pts["9.15"]
    with pytest.raises(FapuError, match=r"ENS needs 9\.15.*MNS needs 9\.15"):
        Fapu.from_feature_points(pts)
    pts = _hand_made_points()
    pts["8.3"] = pts["8.4"]
    with pytest.raises(FapuError, match="degenerate FAPU MW"):
        Fapu.from_feature_points(pts)


def test_visemes_and_expressions():
    assert len(VISEMES) == 15 and len(EXPRESSIONS) == 7
    assert viseme(10).name == "aa" and viseme("aa").phonemes == "A:"
    assert viseme(1).examples.startswith("put")
    assert expression("joy").number == 1 and expression(6).name == "surprise"
    assert "inner eyebrows are bent upward" in expression("sadness").definition
    with pytest.raises(KeyError):
        expression("boredom")


def test_low_level_values_checks_a_stored_pose():
    from codec.faps import low_level_values

    assert low_level_values({"open_jaw": 300, "31": -5}, "pose") == {3: 300, 31: -5}
    for bad, match in (
        ({"nope": 1}, r"pose\.nope: no FAP named"),
        ({"expression": 1}, r"pose\.expression: a pose holds low-level FAPs"),
        ({"open_jaw": True}, r"pose\.open_jaw: expected an integer"),
        ([1, 2], r"pose: expected an object"),
    ):
        with pytest.raises(ValueError, match=match):
            low_level_values(bad, "pose")
