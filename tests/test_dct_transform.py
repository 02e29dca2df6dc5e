"""codec.dct.transform: the orthonormal DCT, the steps, and that the documented error bounds hold."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codec.dct.tables import DC_AC_RATIO, FAP_SCALE, SEGMENT_LENGTH
from codec.dct.transform import basis, error_bounds, forward, quantise, reconstruct, steps


@pytest.mark.parametrize("n", range(1, SEGMENT_LENGTH + 1))
def test_basis_is_orthonormal(n):
    c = basis(n)
    assert np.allclose(c @ c.T, np.eye(n))


def test_basis_rejects_lengths_beyond_a_segment():
    with pytest.raises(ValueError, match="segment length"):
        basis(SEGMENT_LENGTH + 1)


def test_ac_step_is_a_third_of_the_dc_step_and_tracks_qp():
    dc, ac = steps(15, np.array([1, 2, 128]))
    assert FAP_SCALE[15] == 4 and FAP_SCALE[7] == 1
    assert np.allclose(ac, [4, 8, 512]) and np.allclose(dc, DC_AC_RATIO * ac) and DC_AC_RATIO == 3


def test_scale_table_grows_and_spans_the_predictive_quantisers():
    assert len(FAP_SCALE) == 32 and FAP_SCALE[0] == 0
    assert all(a < b for a, b in zip(FAP_SCALE, FAP_SCALE[1:]))
    assert FAP_SCALE[1] < 1 <= 31 < FAP_SCALE[-1]


def test_a_constant_trajectory_has_only_a_dc_coefficient():
    x = np.full((1, SEGMENT_LENGTH), 100.0)
    c = forward(x)
    assert c[0, 0] == pytest.approx(400.0) and np.allclose(c[0, 1:], 0)


@settings(max_examples=150, deadline=None)
@given(
    n=st.integers(1, SEGMENT_LENGTH),
    quant=st.integers(0, 31),
    qp=st.sampled_from([1, 2, 4, 128, 170, 512]),
    data=st.data(),
)
def test_round_trip_error_within_the_documented_bounds(n, quant, qp, data):
    hi = 2000 * qp
    x = np.array([data.draw(st.lists(st.integers(-hi, hi), min_size=n, max_size=n))])
    dc, ac = steps(quant, np.array([qp]))
    y = reconstruct(quantise(forward(x), dc, ac), dc, ac)
    max_bound, rms_bound = error_bounds(n, float(dc[0]), float(ac[0]), tails_dropped=False)
    err = (y - x).astype(float)
    assert np.abs(err).max() <= max_bound + 1e-9
    assert np.sqrt((err**2).mean()) <= rms_bound + 1e-9


def test_quant_zero_is_lossless_on_large_values():
    rng = np.random.default_rng(5)
    x = rng.integers(-200000, 200000, (50, SEGMENT_LENGTH))
    dc, ac = steps(0, np.full(50, 170))
    assert np.array_equal(reconstruct(quantise(forward(x), dc, ac), dc, ac), x)
    assert error_bounds(SEGMENT_LENGTH, float(dc[0]), float(ac[0]), tails_dropped=False) == (0.0, 0.0)

