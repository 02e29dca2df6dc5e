"""The RBF warp on its own: interpolates its controls, is exactly the identity and exactly affine when it should be."""

from __future__ import annotations

import numpy as np
import pytest

from muscles.faces.warp import CalibrationError, RbfWarp, similarity_fit

RNG = np.random.default_rng(5)
SRC = RNG.normal(size=(30, 3)) * 50
PTS = RNG.normal(size=(500, 3)) * 60


def test_identity_targets_give_exactly_the_identity():
    w = RbfWarp(SRC, SRC.copy())
    assert w.is_identity
    np.testing.assert_array_equal(w(PTS), PTS)


def test_controls_reach_their_targets_and_others_follow_smoothly():
    dst = SRC + RNG.normal(size=SRC.shape) * 3
    w = RbfWarp(SRC, dst)
    np.testing.assert_allclose(w(SRC), dst, atol=1e-8)
    # a point half-way between two nearby controls moves by roughly their mean displacement, not wildly
    d = w.displacement(PTS)
    assert np.abs(d).max() < 4 * np.abs(dst - SRC).max()


def test_affine_targets_are_reproduced_exactly_everywhere():
    a = np.array([[1.2, 0.1, 0], [0, 0.9, 0.05], [0.02, 0, 1.1]])
    t = np.array([3.0, -2.0, 7.0])
    w = RbfWarp(SRC, SRC @ a.T + t)
    np.testing.assert_allclose(w(PTS), PTS @ a.T + t, atol=1e-8)
    np.testing.assert_allclose(w.jacobian(PTS[0]), a, atol=1e-6)


def test_coincident_controls_must_agree():
    src = np.vstack([SRC, SRC[:1]])
    dst = np.vstack([SRC, SRC[:1] + 1])
    with pytest.raises(CalibrationError, match=r"feature points 0 and 30 are the same point"):
        RbfWarp(src, dst)
    w = RbfWarp(src, np.vstack([SRC, SRC[:1]]) * 1.1)  # agreeing duplicates are merged
    np.testing.assert_allclose(w(PTS), PTS * 1.1, atol=1e-8)


def test_too_few_or_coplanar_controls_are_refused():
    with pytest.raises(CalibrationError, match="at least 4 feature points"):
        RbfWarp(SRC[:3], SRC[:3] + 1)
    flat = SRC.copy()
    flat[:, 2] = 0
    with pytest.raises(CalibrationError, match="not all in one plane"):
        RbfWarp(flat, flat * 1.1)


def test_similarity_fit_recovers_scale_rotation_translation():
    c, s = np.cos(0.3), np.sin(0.3)
    r = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    scale, rr, t = similarity_fit(SRC, 1.3 * SRC @ r.T + [1, 2, 3])
    assert scale == pytest.approx(1.3)
    np.testing.assert_allclose(rr, r, atol=1e-12)
    np.testing.assert_allclose(t, [1, 2, 3], atol=1e-9)
