"""FDP calibration of the default face: identity, uniform scale (FAPU and displacements x1.2), partial targets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codec.faps import fap
from muscles.deform import Deformer
from muscles.faces.calibrate import calibrate_face
from muscles.faces.featurefile import FeaturePoints, read_feature_points, write_feature_points
from muscles.faces.mesh import load_face
from muscles.faces.warp import CalibrationError
from muscles.rig_build import build_rig

SAMPLES = Path(__file__).resolve().parents[1] / "assets" / "samples"


@pytest.fixture(scope="module")
def face():
    return load_face()


@pytest.fixture(scope="module")
def rig(face):
    return build_rig(face)


def joy_frame() -> np.ndarray:
    """A joy-like low-level frame: mouth corners up and out, inner brows up, cheeks lifted, lips parted."""
    v = np.zeros(68, dtype=np.int64)
    for name, value in {
        "raise_l_cornerlip_o": 180, "raise_r_cornerlip_o": 180, "stretch_l_cornerlip_o": 120,
        "stretch_r_cornerlip_o": 120, "raise_l_i_eyebrow": 150, "raise_r_i_eyebrow": 150,
        "lift_l_cheek": 200, "lift_r_cheek": 200, "lower_t_midlip": -80, "raise_b_midlip": -90,
    }.items():  # fmt: skip
        v[fap(name).index] = value
    return v


def test_calibrating_to_its_own_feature_points_changes_nothing(face, rig):
    out, report = calibrate_face(face, face.fp_positions())
    assert np.abs(out.points - face.points).max() <= 1e-9
    for k, p in face.pivots.items():
        np.testing.assert_allclose(out.pivots[k], p, rtol=0, atol=1e-9)
    for k, p in face.virtual_points.items():
        np.testing.assert_allclose(out.virtual_points[k], p, rtol=0, atol=1e-9)
    assert out.feature_points == face.feature_points
    assert report.max_vertex_move <= 1e-9
    rig2 = build_rig(out, template=rig)
    for k in ("ES", "ENS", "MNS", "MW", "IRISD"):
        assert rig2.fapu[k] == pytest.approx(rig.fapu[k], rel=1e-12)
    a = Deformer(face, rig).deform(joy_frame())
    b = Deformer(out, rig2).deform(joy_frame())
    assert np.abs(a - b).max() <= 1e-9


def test_scaling_the_feature_points_by_1_2_scales_fapu_and_displacements_by_1_2(face, rig):
    out, report = calibrate_face(face, {k: 1.2 * p for k, p in face.fp_positions().items()})
    np.testing.assert_allclose(out.points, 1.2 * face.points, rtol=0, atol=1e-7)
    assert report.eye_scale == pytest.approx({"eye_l": 1.2, "eye_r": 1.2}, rel=1e-6)
    rig2 = build_rig(out, template=rig)
    for k in ("ES", "ENS", "MNS", "MW", "IRISD"):
        assert rig2.fapu[k] == pytest.approx(1.2 * rig.fapu[k], rel=1e-9)
    # muscles refitted, radii kept in proportion to the FAPU
    assert [m.name for m in rig2.muscles] == [m.name for m in rig.muscles]
    for m0, m1 in zip(rig.muscles, rig2.muscles, strict=True):
        if m0.kind == "parallel":
            assert m1.radius == pytest.approx(1.2 * m0.radius, rel=1e-9), m0.name
        else:
            assert (m1.a, m1.b) == pytest.approx((1.2 * m0.a, 1.2 * m0.b), rel=1e-9), m0.name
            np.testing.assert_allclose(m1.centre, 1.2 * m0.centre, atol=1e-7)
    frame = joy_frame()
    d0 = Deformer(face, rig).deform(frame) - face.points
    d1 = Deformer(out, rig2).deform(frame) - out.points
    assert np.abs(d0).max() > 1.0  # the frame does move the face (mm)
    moved = np.linalg.norm(d0, axis=1) > 1e-6
    np.testing.assert_allclose(d1[moved], 1.2 * d0[moved], rtol=1e-6, atol=1e-9)
    assert np.abs(d1[~moved]).max() <= 1e-6


def test_the_same_fap_stream_moves_a_face_scaled_by_1_2_1_2_times_as_far(face, rig):
    """A whole stream (the committed sample of all six expressions), frame by frame, high-level FAPs resolved."""
    from codec.fapfile import read_fap
    from muscles.resolve import FrameResolver

    seq = read_fap(SAMPLES / "expressions.fap")
    big, _ = calibrate_face(face, {k: 1.2 * p for k, p in face.fp_positions().items()})
    d0, d1 = Deformer(face, rig), Deformer(big, build_rig(big, template=rig))
    resolver = FrameResolver()
    frames = resolver.resolve_all(seq)
    assert len(frames) > 10
    worst, moving = 0.0, 0
    sampled = frames[:: max(1, len(frames) // 12)]
    for frame in sampled:
        a = d0.deform(frame) - face.points
        b = d1.deform(frame) - big.points
        worst = max(worst, float(np.abs(b - 1.2 * a).max()))
        moving += np.abs(a).max() > 0.5
    assert moving >= len(sampled) // 2  # the stream does animate the face
    assert worst <= 1e-6


def test_targets_from_a_text_file_give_the_same_face(face, tmp_path):
    targets = {k: 1.2 * p for k, p in face.fp_positions().items()}
    path = tmp_path / "targets.txt"
    write_feature_points(path, FeaturePoints.from_coords(targets))
    a, _ = calibrate_face(face, targets)
    b, _ = calibrate_face(face, read_feature_points(path))
    np.testing.assert_array_equal(a.points, b.points)


def test_partial_targets_land_exactly_and_the_rest_follows_smoothly(face):
    pos = face.fp_positions()
    free = {"2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9", "8.1", "8.2", "8.5", "8.6", "8.7", "8.8",
            "8.9", "8.10"}  # the lips are not listed: they must follow the corners
    targets = {k: p for k, p in pos.items() if k not in free}
    targets["8.3"] = pos["8.3"] + [4.0, 0, 0]  # a wider mouth
    targets["8.4"] = pos["8.4"] - [4.0, 0, 0]
    out, _ = calibrate_face(face, targets)
    for k, t in targets.items():
        np.testing.assert_array_equal(out.fp_position(k), t)
    # the unlisted lip points widen with the corners, the nearer the corner the more, never more than it
    dx = {k: out.fp_position(k)[0] - pos[k][0] for k in ("2.4", "8.5", "8.7", "8.1")}
    assert 2.0 < dx["2.4"] < 4.0 and 0.5 < dx["8.5"] < 4.0 and 0.5 < dx["8.7"] < 4.0
    assert abs(dx["8.1"]) < 1e-3  # the middle stays in the middle (face and targets are near symmetric)
    # far from the mouth almost nothing moves, and nothing moves much more than the corners did (a smooth
    # interpolant may overshoot its controls a little)
    move = np.linalg.norm(out.points - face.points, axis=1)
    assert move[face.groups["forehead"]].max() < 0.5
    assert move.max() <= 1.05 * 4.0


def test_eyes_stay_spheres_under_a_non_uniform_warp(face):
    pos = face.fp_positions()
    out, report = calibrate_face(face, {k: p * [1.15, 0.95, 1.0] for k, p in pos.items()})
    for side in ("l", "r"):
        ids = face.groups[f"eyeball_{side}"]
        r0 = np.linalg.norm(face.points[ids] - face.pivots[f"eye_{side}"], axis=1)
        r1 = np.linalg.norm(out.points[ids] - out.pivots[f"eye_{side}"], axis=1)
        ratio = r1 / r0
        assert ratio.std() < 1e-9  # uniform scale about the pivot: still a sphere
        assert ratio.mean() == pytest.approx(report.eye_scale[f"eye_{side}"], rel=1e-9)
    # the pupils are exactly where the targets put them
    np.testing.assert_array_equal(out.fp_position("3.5"), pos["3.5"] * [1.15, 0.95, 1.0])


def test_points_sharing_a_place_steer_by_their_mean_and_the_report_says_so(face):
    pos = face.fp_positions()
    shared = [(a, b) for a in pos for b in pos if a < b and np.array_equal(pos[a], pos[b])]
    if not shared:
        pytest.skip("the default face has no two feature points at one place")
    a, b = shared[0]
    targets = dict(pos)
    targets[a] = pos[a] + [0, 0.5, 0]
    out, report = calibrate_face(face, targets)
    assert f"{a} and {b}" in report.merged or f"{b} and {a}" in report.merged
    assert any("steer the warp by their mean" in line for line in report.lines())


def test_targets_with_a_degenerate_fapu_are_refused_naming_the_file(face, tmp_path):
    pos = face.fp_positions()
    pos["8.3"], pos["8.4"] = pos["8.4"].copy(), pos["8.3"].copy()  # mouth corners crossed over
    path = tmp_path / "crossed.txt"
    write_feature_points(path, FeaturePoints.from_coords(pos))
    with pytest.raises(CalibrationError, match=r"crossed\.txt: the calibrated face would have no usable FAPU: "
                                               r"degenerate FAPU MW: 8\.3 - 8\.4 along x is -"):
        calibrate_face(face, read_feature_points(path))


def test_vertex_ids_are_refused_as_calibration_targets(face):
    pts = FeaturePoints(path="t.txt", vertices={"3.5": 10}, lines={"3.5": 4})
    with pytest.raises(CalibrationError, match=r"t\.txt:4: point 3\.5 names a vertex"):
        calibrate_face(face, pts)


def test_targets_that_fold_the_face_are_refused(face):
    pos = face.fp_positions()
    mirrored = {k: p * [-1, 1, 1] for k, p in pos.items()}  # left and right swapped: a fold, not a face
    with pytest.raises(CalibrationError, match="folds the face over"):
        calibrate_face(face, mirrored)
