"""Muscle tuning and the overlay geometry, headless (no Qt): the models the muscle panel and overlays show."""

import copy
import json

import numpy as np
import pytest

from editor.tuning import MuscleTuning, TuningError
from editor.view.muscle_geometry import muscle_shapes


@pytest.fixture(scope="module")
def base_scene():
    from editor.scene import load_scene

    return load_scene()


@pytest.fixture
def scene(base_scene):
    from editor.scene import Scene

    s = Scene(base_scene.face, copy.deepcopy(base_scene.rig), library=base_scene.library)
    s.rebuild_deformer()
    return s


def test_set_radius_updates_rig_deformer_and_signals(scene):
    t = MuscleTuning(scene)
    seen = []
    t.changed.connect(seen.append)
    w0 = scene.deformer.weights("brow_l_inner")
    r0 = t.get("brow_l_inner", "radius")
    t.set("brow_l_inner", "radius", r0 * 1.5)
    assert scene.rig.muscle("brow_l_inner").radius == pytest.approx(r0 * 1.5)
    w1 = scene.deformer.weights("brow_l_inner")
    assert (w1 > 0).sum() > (w0 > 0).sum()
    assert seen == ["brow_l_inner"]
    t.set("brow_l_inner", "radius", r0 * 1.5)  # same value: no rebuild, no signal
    assert seen == ["brow_l_inner"]


def test_bad_values_are_refused_with_the_field(scene):
    t = MuscleTuning(scene)
    with pytest.raises(TuningError, match=r"brow_l_inner.radius = -1"):
        t.set("brow_l_inner", "radius", -1)
    with pytest.raises(TuningError, match=r"mouth_upper.outer_ratio = 1"):
        t.set("mouth_upper", "outer_ratio", 1.0)
    with pytest.raises(TuningError, match="no parameter 'a'"):
        t.set("brow_l_inner", "a", 3)


def test_orbicular_centre_and_axes(scene):
    t = MuscleTuning(scene)
    c0 = scene.rig.muscle("mouth_upper").centre.copy()
    t.set("mouth_upper", "centre_y", c0[1] + 2.0)
    assert np.allclose(scene.rig.muscle("mouth_upper").centre, c0 + [0, 2.0, 0])
    t.set("mouth_upper", "b", t.get("mouth_upper", "b") * 1.3)
    assert t.get("mouth_upper", "b") == pytest.approx(scene.rig.muscle("mouth_upper").b)


def test_rules_are_validated_by_the_rig(scene):
    t = MuscleTuning(scene)
    rules = json.loads(t.rules_text("mouth_upper"))
    rules["attenuate"]["nose"] = 0.5
    t.set_rules_text("mouth_upper", json.dumps(rules))
    assert scene.rig.muscle("mouth_upper").rules.attenuate["nose"] == 0.5
    with pytest.raises(TuningError, match="not one of this rig's groups"):
        t.set_rules_text("mouth_upper", json.dumps({"exclude": ["no_such_group"]}))
    with pytest.raises(TuningError, match="not valid JSON"):
        t.set_rules_text("mouth_upper", "{exclude")
    with pytest.raises(TuningError, match="attenuate.nose"):
        t.set_rules_text("mouth_upper", json.dumps({"attenuate": {"nose": 3}}))


def test_shapes_follow_the_rig(scene):
    from muscles.model import rotation_2d, to_frame

    shapes = muscle_shapes(scene.face, scene.rig)
    assert set(shapes) == {m.name for m in scene.rig.muscles}
    brow = shapes["brow_l_inner"]
    m = scene.rig.muscle("brow_l_inner")
    assert brow.kind == "parallel" and brow.radius == m.radius
    assert np.allclose(brow.centre, scene.face.points[scene.face.feature_points[m.point]])
    mouth = scene.rig.muscle("mouth_upper")
    s = shapes["mouth_upper"]
    uv = to_frame(s.outer_curve, mouth.centre, mouth.frame)[:, :2] @ rotation_2d(mouth.angle)
    assert np.allclose(uv[:, 0] ** 2 / mouth.a**2 + uv[:, 1] ** 2 / mouth.b**2, mouth.outer_ratio)
    # laid on the skin: every sample is in front of the ellipse's plane, none deep inside the head
    depth = to_frame(s.control_curve, mouth.centre, mouth.frame)[:, 2]
    assert depth.min() > -mouth.depth and depth.max() < 15
    # each mouth corner's reach is drawn round it, on the ring's side: seen along the ring's normal, arcs of
    # CORNER_REACH MW0 up, down and inwards and CORNER_REACH_OUT straight out, the upper ring's above the mouth's
    # axis and the lower's below
    from muscles.deform import CORNER_REACH, CORNER_REACH_OUT
    from muscles.model import corner_reach_towards

    fps = scene.rig.feature_points
    for ring, sign in (("mouth_upper", 1), ("mouth_lower", -1)):
        m = scene.rig.muscle(ring)
        curves = shapes[ring].reach_curves
        assert len(curves) == 2
        for c, point in zip(sorted(curves, key=lambda c: c[:, 0].mean()), ("8.4", "8.3")):
            corner = scene.face.points[fps[point]]
            flat = to_frame(c, corner, m.frame)
            flat[:, 2] = 0.0
            r = np.linalg.norm(flat, axis=1)
            ring_plane = flat @ np.asarray(m.frame)  # back in the face's axes, in the ring's plane
            mw0 = 1024 * scene.rig.fapu.MW
            side = -1.0 if point == "8.4" else 1.0  # 8.4 is the right corner, on the face's −x side
            assert np.allclose(r, corner_reach_towards(ring_plane, side, CORNER_REACH * mw0, CORNER_REACH_OUT * mw0),
                               rtol=0.02)  # fmt: skip
            assert r.min() < 1.05 * CORNER_REACH * mw0 and r.max() > 0.95 * CORNER_REACH_OUT * mw0
            assert 40 <= len(c) <= 57
            y = (to_frame(c, m.centre, m.frame)[:, :2] @ rotation_2d(m.angle))[:, 1]
            assert (sign * y >= 0).all()
            step = np.linalg.norm(np.diff(to_frame(c, corner, m.frame)[:, :2], axis=0), axis=1)
            assert step.max() < 3 * np.median(step)  # one arc, no chord across the circle
    assert shapes["eyelid_upper_l"].reach_curves == ()
