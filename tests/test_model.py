"""The paper's formulas: values at the landmarks, continuity, support, quadrant signs, ellipse fitting."""

from __future__ import annotations

import numpy as np
import pytest

from muscles import model
from muscles.model import (
    between_contours,
    ellipse_curve,
    ellipse_distance,
    fit_ellipse,
    hat_weights,
    orbicular_displacement,
    orbicular_falloff,
    parallel_falloff,
    plane_frame,
    quadrant_signs,
    radius_falloff,
    to_frame,
)


def test_parallel_values_at_zero_half_and_full_radius():
    R = 12.0
    w = parallel_falloff(np.array([0.0, R / 2, R, 2 * R]), R)
    assert w[0] == pytest.approx(1.0)
    assert w[1] == pytest.approx(np.cos(np.pi / 4))
    assert w[2] == pytest.approx(0.0, abs=1e-12)
    assert w[3] == 0.0


def test_parallel_is_monotonic_and_rejects_bad_radius():
    d = np.linspace(0, 10, 101)
    w = parallel_falloff(d, 8.0)
    assert np.all(np.diff(w) <= 1e-15)
    with pytest.raises(ValueError, match="radius"):
        parallel_falloff(d, 0.0)


def test_orbicular_values_inside_on_and_outside():
    R = 3.0
    w = orbicular_falloff(np.array([0.0, 0.5, 1.0, 2.0, 3.0, 3.5]), R)
    assert w[0] == pytest.approx(0.0)
    assert w[1] == pytest.approx(np.sin(np.pi / 4))
    assert w[2] == pytest.approx(1.0)
    assert w[3] == pytest.approx(np.cos(0.5 * np.pi / 2))  # halfway between the ellipse and R
    assert w[4] == pytest.approx(0.0, abs=1e-12)
    assert w[5] == 0.0


def test_orbicular_is_continuous_at_the_ellipse():
    R = 2.5
    eps = 1e-7
    below, at, above = orbicular_falloff(np.array([1 - eps, 1.0, 1 + eps]), R)
    assert abs(below - at) < 1e-6 and abs(above - at) < 1e-6


def test_the_mouths_radius_falloff_keeps_the_reach_and_drops_less_steeply_at_its_end():
    R = 4.8
    dn = np.linspace(1.0, R, 2001)
    w = radius_falloff(dn, R)
    assert w[0] == pytest.approx(1.0) and w[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(np.diff(w) <= 1e-15)
    assert np.all(radius_falloff(np.linspace(R + 1e-6, 40, 20), R) == 0.0)
    assert np.all(radius_falloff(np.array([0.0, 0.5, 1.0]), R) == 1.0)
    # per unit of normalised radius √dn the paper's profile is steepest at its end; this one is flatter there
    s = np.sqrt(dn)
    paper = orbicular_falloff(dn, R)
    steep = lambda f: float(np.max(-np.diff(f) / np.diff(s)))  # noqa: E731
    assert steep(w) == pytest.approx(np.pi / 2 / (np.sqrt(R) - 1), rel=1e-3)
    assert steep(paper) == pytest.approx(np.pi / 2 * 2 * np.sqrt(R) / (R - 1), rel=1e-3)
    assert steep(w) < 0.75 * steep(paper)
    with pytest.raises(ValueError, match="R must be > 1"):
        radius_falloff(np.array([0.5]), 1.0)


def test_between_contours_carries_the_inner_place_to_the_outer_contour_knot_to_knot():
    ki, ko = np.array([-0.77, -0.35, 0.0, 0.35, 0.77]), np.array([-0.88, -0.53, 0.0, 0.53, 0.88])
    s = np.linspace(-1.0, 1.0, 41)
    np.testing.assert_array_equal(between_contours(s, np.ones_like(s), ki, ko), s)  # on the outer contour: itself
    np.testing.assert_allclose(between_contours(ki, np.zeros(5), ki, ko), ko)  # the inner knots land on the outer
    half = between_contours(np.array([0.77]), np.array([0.5]), ki, ko)
    assert half[0] == pytest.approx(0.5 * 0.88 + 0.5 * 0.77)
    assert np.all(np.diff(between_contours(s, np.full_like(s, 0.3), ki, ko)) >= 0)  # keeps the order along the lip
    np.testing.assert_array_equal(between_contours(s, np.zeros_like(s), ki, ko[::-1]), s)  # no correspondence


def test_orbicular_zero_beyond_R_and_rejects_ratio_at_most_one():
    assert np.all(orbicular_falloff(np.linspace(2.0001, 50, 40), 2.0) == 0.0)
    with pytest.raises(ValueError, match="R must be > 1"):
        orbicular_falloff(np.array([0.5]), 1.0)


def test_quadrant_signs_carry_an_expansion_outwards():
    x = np.array([3.0, -3.0, -3.0, 3.0, 0.0])
    y = np.array([2.0, 2.0, -2.0, -2.0, 0.0])
    sx, sy = quadrant_signs(x, y)
    assert sx.tolist() == [1, -1, -1, 1, 1]
    assert sy.tolist() == [1, 1, -1, -1, 1]
    d = orbicular_displacement(x[:4], y[:4], dx=1.0, dy=1.0, a=4.0, b=3.0, R=2.0)
    # every point moves away from the centre: the displacement has the point's own signs
    assert np.all(np.sign(d) == np.sign(np.column_stack([x[:4], y[:4]])))
    # and the magnitudes are the same in all four quadrants (first-quadrant formula, mirrored)
    assert np.allclose(np.abs(d), np.abs(d[0]))


def test_ellipse_distance_is_one_on_the_ellipse():
    t = np.linspace(0, 2 * np.pi, 17)
    assert np.allclose(ellipse_distance(5 * np.cos(t), 2 * np.sin(t), 5, 2), 1.0)


@pytest.mark.parametrize("angle", [0.0, 0.3, -0.5])
def test_fit_ellipse_recovers_a_rotated_ellipse(angle):
    t = np.linspace(0, 2 * np.pi, 9)[:-1]
    a, b, c = 27.0, 9.0, np.array([1.5, -40.0])
    local = np.column_stack([a * np.cos(t), b * np.sin(t)])
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    pts = c + local @ rot.T
    centre, fa, fb, fang = fit_ellipse(pts)
    assert np.allclose(centre, c, atol=1e-6)
    assert fa == pytest.approx(a, rel=1e-6) and fb == pytest.approx(b, rel=1e-6)
    assert np.isclose(np.cos(fang - angle), 1.0, atol=1e-9) or np.isclose(np.cos(fang - angle), -1.0, atol=1e-9)


def test_fit_ellipse_exact_through_four_eye_points():
    pts = np.array([[15.0, 0.0], [-15.0, 0.0], [0.5, 5.0], [0.5, -6.0]])
    centre, a, b, ang = fit_ellipse(pts, angle=0.0)
    dn = ellipse_distance(pts[:, 0] - centre[0], pts[:, 1] - centre[1], a, b)
    assert np.allclose(dn, 1.0, atol=1e-9)


def test_fit_ellipse_rejects_collinear_points():
    with pytest.raises(ValueError):
        fit_ellipse(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]), angle=0.0)


def test_ellipse_curve_lies_on_the_plane_and_the_ellipse():
    frame = plane_frame(np.array([[0, 0, 0], [1, 0, 0.2], [0, 1, 0.1], [1, 1, 0.3]], dtype=float))
    c = np.array([2.0, 3.0, 4.0])
    curve = ellipse_curve(c, 6.0, 2.0, 0.25, frame, n=32)
    assert curve.shape == (33, 3) and np.allclose(curve[0], curve[-1])
    local = to_frame(curve, c, frame)
    assert np.allclose(local[:, 2], 0.0, atol=1e-12)
    rot = np.array([[np.cos(0.25), np.sin(0.25)], [-np.sin(0.25), np.cos(0.25)]])
    uv = local[:, :2] @ rot.T
    assert np.allclose(ellipse_distance(uv[:, 0], uv[:, 1], 6.0, 2.0), 1.0)


def test_plane_frame_keeps_left_and_out_of_the_face():
    f = plane_frame(np.array([[0, 0, 0], [10, 0, -1], [0, 10, 0], [10, 10, -1]], dtype=float))
    assert np.allclose(f @ f.T, np.eye(3))
    assert f[0, 0] > 0.9 and f[2, 2] > 0.9 and f[1, 1] > 0.9


def test_hat_weights_are_a_partition_with_one_at_each_knot():
    knots = np.array([-1.0, -0.5, 0.0, 0.4, 1.0])
    s = np.linspace(-1.2, 1.2, 241)
    w = hat_weights(s, knots)
    assert np.allclose(w.sum(axis=0), 1.0)
    at = hat_weights(knots, knots)
    assert np.allclose(at, np.eye(len(knots)))
    # unsorted knots give the same weights, row for row
    perm = np.array([3, 0, 4, 1, 2])
    assert np.allclose(hat_weights(s, knots[perm]), w[perm])


def test_a_lip_push_shares_its_own_lip_in_the_middle_and_half_beyond_the_corners():
    x = np.linspace(-40.0, 40.0, 801)
    own, other = (model.lip_push_share(x, np.full(len(x), o), 20.0, 25.0) for o in (True, False))
    np.testing.assert_allclose(own + other, 1.0)
    inner = np.abs(x) <= model.PUSH_SHARED_FROM * np.where(x >= 0, 20.0, 25.0)
    assert np.all(own[inner] == 1.0) and np.all(other[inner] == 0.0)
    np.testing.assert_allclose(own[(x >= 20.0) | (x <= -25.0)], 0.5)
    right, left = x <= 0, x >= 0  # from the middle out to each corner the share only goes down, without a jump
    assert np.all(np.diff(own[left]) <= 1e-12) and np.all(np.diff(own[right]) >= -1e-12)
    assert np.abs(np.diff(own)).max() < 0.05


def test_a_corners_sideways_share_runs_evenly_from_the_middle_and_holds_beyond_the_corner():
    s = np.linspace(-1.2, 1.2, 25)
    w = model.sideways_share(s, 0.0, 1.0)
    np.testing.assert_allclose(w[s <= 0], 0.0)
    np.testing.assert_allclose(w[(s > 0) & (s < 1)], s[(s > 0) & (s < 1)])
    np.testing.assert_allclose(w[s >= 1], 1.0)
    np.testing.assert_allclose(model.sideways_share(s, 0.0, -1.0)[s <= -1], 1.0)  # the other side's corner


def test_eased_step_turns_an_attenuations_step_into_an_even_ease():
    """A group attenuated × 0.25 next to skin at 1 is a step at its edge; the eased weights go from 0.25 to 1 across
    ``width`` mm centred on it, without a jump between neighbours, and stay as they were away from the edge."""
    from muscles.model import eased_step

    x = np.linspace(-20.0, 20.0, 401)
    pts = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    inside = x < 0
    step = np.where(inside, 0.25, 1.0)
    eased = step * eased_step(pts, inside, 0.25, 8.0)
    assert np.allclose(eased[x < -4.5], 0.25) and np.allclose(eased[x > 4.5], 1.0)
    assert np.all(np.diff(eased) >= -1e-12)  # rises evenly across the edge
    assert np.abs(np.diff(eased)).max() < 0.05  # the step (0.75 at the edge) is gone
    assert np.allclose(eased_step(pts, np.zeros_like(inside), 0.25, 8.0), 1.0)  # no group: nothing changes
    stilled = np.where(inside, 0.0, 1.0) * eased_step(pts, inside, 0.0, 8.0)  # a group the muscle leaves still
    assert np.isfinite(stilled).all() and np.allclose(stilled[inside], 0.0) and np.allclose(stilled[x > 4.5], 1.0)


def test_signed_edge_distance_of_a_group_the_face_lacks_or_fills():
    """A rig's attenuation may name a group the face lacks: its distance is the cap everywhere (it raised on the
    empty group's bounds before)."""
    from muscles.model import signed_edge_distance

    pts = np.random.default_rng(0).normal(size=(50, 3))
    assert np.all(signed_edge_distance(pts, np.zeros(50, dtype=bool), 2.0) == 2.0)
    assert np.all(signed_edge_distance(pts, np.ones(50, dtype=bool), 2.0) == -2.0)
    inside = pts[:, 0] > 0
    d = signed_edge_distance(pts, inside, 10.0)
    assert np.all(d[inside] < 0) and np.all(d[~inside] > 0)
