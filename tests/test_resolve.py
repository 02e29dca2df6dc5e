"""High-level FAPs: the blending formulas, def bits, init_face, mask type 1/2 and the libraries."""

from __future__ import annotations

import json

import numpy as np
import pytest

from codec.faps import fap
from codec.sequence import FapSequence
from muscles.resolve import (
    FrameResolver,
    Library,
    LibraryError,
    contributions,
    interpolation_sources,
    load_library,
    parse_library_table,
    resolve_pose,
)


def _lib() -> Library:
    v = {k: np.zeros(68) for k in range(1, 15)}
    e = {k: np.zeros(68) for k in range(1, 7)}
    v[2][fap("open_jaw").index] = 630
    v[10][fap("open_jaw").index] = 63
    v[10][fap("stretch_l_cornerlip").index] = 126
    e[1][fap("raise_l_cornerlip_o").index] = 630
    e[6][fap("raise_l_i_eyebrow").index] = 315
    return Library(v, e)


def _seq(n: int) -> FapSequence:
    s = FapSequence.empty(n)
    return s


def test_viseme_blend_follows_the_paper():
    lib = _lib()
    jaw = fap("open_jaw").index
    # "f-A:" over 5 frames: select1 = 2 (FF), select2 = 10 (aa), blend 63, 48, 32, 16, 0
    for blend in (63, 48, 32, 16, 0):
        out = resolve_pose(viseme=(2, 10, blend), library=lib)
        assert out[jaw] == pytest.approx(630 * blend / 63 + 63 * (1 - blend / 63))
    out = resolve_pose(viseme=(2, 10, 0), library=lib)
    assert out[fap("stretch_l_cornerlip").index] == pytest.approx(126)


def test_expression_blend_follows_the_paper():
    lib = _lib()
    out = resolve_pose(expression=(1, 21, 6, 42), library=lib)
    assert out[fap("raise_l_cornerlip_o").index] == pytest.approx(630 * 21 / 63)
    assert out[fap("raise_l_i_eyebrow").index] == pytest.approx(315 * 42 / 63)


def test_low_level_adds_on_top_and_contributions_say_what_the_high_level_gives():
    lib = _lib()
    low = np.zeros(68)
    low[fap("open_jaw").index] = 100
    low[0] = 99  # the high-level slots of a low-level vector are ignored
    out = resolve_pose(low, viseme=(2, 0, 63), expression=(1, 63), library=lib)
    assert out[0] == 0 and out[fap("open_jaw").index] == pytest.approx(730)
    c = contributions(viseme=(2, 0, 63), expression=(1, 63), library=lib)
    assert np.nonzero(c["viseme"])[0].tolist() == [fap("open_jaw").index]
    assert np.nonzero(c["expression"])[0].tolist() == [fap("raise_l_cornerlip_o").index]


def test_mask_type_1_holds_unsent_values():
    s = _seq(3)
    k = fap("open_jaw").index
    s.mask[0, k], s.values[0, k] = True, 200
    s.mask[2, k], s.values[2, k] = True, 50
    r = FrameResolver(_lib())
    assert [r.resolve(s, i)[k] for i in range(3)] == [200, 200, 50]
    assert np.allclose(r.resolve_all(s)[:, k], [200, 200, 50])


def test_mask_type_2_fills_from_the_twin_then_the_other_contour():
    assert interpolation_sources(fap("raise_l_cornerlip").number) == [13, 59, 60]
    assert interpolation_sources(fap("raise_l_i_eyebrow").number) == [32]
    s = _seq(2)
    li, ri, lo = (fap(n).index for n in ("raise_l_cornerlip", "raise_r_cornerlip", "raise_l_cornerlip_o"))
    s.mask[0, ri], s.values[0, ri] = True, 120  # left unsent, right sent: left copies right
    s.interpolate[0, li] = True
    s.mask[1, lo], s.values[1, lo] = True, 77  # neither twin sent: inner from outer
    s.interpolate[1, li] = True
    s.interpolate[1, ri] = True
    r = FrameResolver(_lib())
    out = r.resolve_all(s)
    assert out[0, li] == 120 and out[1, li] == 77
    assert out[1, ri] == 77  # right inner: its twin and right outer are unsent, so the left outer fills it


def test_viseme_def_defines_the_table_while_the_stream_plays():
    lib = _lib()
    s = _seq(3)
    jaw = fap("open_jaw").index
    s.mask[0, 0] = True
    s.viseme[0] = (5, 0, 63, 1)  # define viseme 5 from this frame's low-level FAPs
    s.mask[0, jaw], s.values[0, jaw] = True, 444
    s.mask[1, jaw], s.values[1, jaw] = True, 0
    s.mask[2, 0] = True
    s.viseme[2] = (5, 0, 63, 0)  # select it later without sending the FAPs
    r = FrameResolver(lib)
    out = r.resolve_all(s)
    assert out[0, jaw] == 444  # shown once, not doubled
    assert out[1, jaw] == 0
    assert out[2, jaw] == pytest.approx(444)
    assert not lib.viseme(5).any()  # the library itself is untouched: the table belongs to the decoder


def test_expression_def_and_init_face():
    lib = _lib()
    s = _seq(4)
    brow = fap("raise_l_i_eyebrow").index
    s.mask[0, brow], s.values[0, brow] = True, 300
    s.mask[0, 1] = True
    s.expression[0] = (3, 63, 0, 0, 0, 1)  # define anger from the frame
    s.mask[1, 1] = True
    s.expression[1] = (0, 0, 0, 0, 1, 0)  # init_face: held values reset to neutral
    s.mask[2, 1] = True
    s.expression[2] = (3, 63, 0, 0, 0, 0)
    out = FrameResolver(lib).resolve_all(s)
    assert out[0, brow] == 300
    assert out[1, brow] == 0
    assert out[2, brow] == pytest.approx(300)


def test_random_access_matches_playing_forwards():
    rng = np.random.default_rng(3)
    s = _seq(30)
    s.mask[:, 2:] = rng.random((30, 66)) < 0.3
    s.values[:, 2:] = rng.integers(-300, 300, (30, 66))
    s.mask[::4, 0] = True
    s.viseme[::4] = [rng.integers(0, 15), rng.integers(0, 15), rng.integers(0, 64), 0]
    r = FrameResolver(_lib())
    forward = r.resolve_all(s)
    state = r.new_state()
    for i in (29, 3, 17, 18, 0, 29):
        assert np.allclose(r.resolve(s, i, state), forward[i])
    with pytest.raises(IndexError):
        r.resolve(s, 30)


def test_default_library_has_every_viseme_and_expression():
    lib = Library.default()
    assert sorted(lib.visemes) == list(range(1, 15)) and sorted(lib.expressions) == list(range(1, 7))
    jaw = fap("open_jaw").index
    assert lib.viseme(10)[jaw] > lib.viseme(12)[jaw] > 0  # aa opens wider than ih
    assert lib.viseme(1)[jaw] == 0  # PP: lips closed
    assert lib.viseme(14)[fap("push_t_lip").index] > 0  # ou protrudes the lips
    joy, sad = lib.expression(1), lib.expression(2)
    assert joy[fap("raise_l_cornerlip_o").index] > 0 > sad[fap("raise_l_cornerlip_o").index]
    assert sad[fap("raise_l_i_eyebrow").index] > 0  # inner brows bent upward
    anger = lib.expression(3)
    assert anger[fap("raise_l_i_eyebrow").index] < 0 and anger[fap("squeeze_l_eyebrow").index] > 0
    surprise = lib.expression(6)
    assert surprise[jaw] > 0 and surprise[fap("close_t_l_eyelid").index] < 0
    disgust = lib.expression(5)
    assert disgust[fap("lower_t_lip_lm_o").index] != disgust[fap("lower_t_lip_rm_o").index]  # asymmetric


def test_library_save_load_round_trip(tmp_path):
    lib = Library.default()
    lib.save(tmp_path / "v.json", tmp_path / "e.json")
    back = load_library(tmp_path / "v.json", tmp_path / "e.json")
    for k in range(1, 15):
        assert np.array_equal(back.viseme(k), lib.viseme(k))
    for k in range(1, 7):
        assert np.array_equal(back.expression(k), lib.expression(k))


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d.__setitem__("version", 7), "unsupported version 7"),
        (lambda d: d.__setitem__("kind", "expressions"), "kind: must be 'visemes'"),
        (lambda d: d["entries"][0].__setitem__("number", 15), r"entries\[0\]\.number: must be 1\.\.14"),
        (
            lambda d: d["entries"][1]["faps"].__setitem__("open_mouth", 3),
            r"entries\[1\]\.faps\.open_mouth: no such FAP",
        ),
        (lambda d: d["entries"][1]["faps"].__setitem__("viseme", 3), "low-level FAPs"),
        (lambda d: d["entries"][2]["faps"].__setitem__("open_jaw", "x"), "must be a number"),
        (lambda d: d["entries"].append(dict(d["entries"][0])), "defined twice"),
    ],
)
def test_library_validation_names_the_field(mutate, message):
    from muscles.resolve import LIBRARY_DIR

    d = json.loads((LIBRARY_DIR / "visemes.json").read_text())
    mutate(d)
    with pytest.raises(LibraryError, match=message):
        parse_library_table(d, "visemes", "v.json")


def test_committed_libraries_are_what_the_authoring_module_makes():
    from muscles.library import build_library

    built, committed = build_library(), Library.default()
    for k in range(1, 15):
        assert np.array_equal(built.viseme(k), committed.viseme(k)), k
    for k in range(1, 7):
        assert np.array_equal(built.expression(k), committed.expression(k)), k
