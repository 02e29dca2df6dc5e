"""Lids over the eyes (issue 13): never in the eyeball, covering the iris when closed, following the gaze."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codec.faps import fap
from muscles.deform import Deformer
from muscles.faces.check import FaceChecker
from muscles.lids import EyeSurface
from muscles.rig_build import load_face_and_rig

SAMPLE = Path(__file__).resolve().parents[1] / "assets" / "samples" / "blinks_head.fap"
KIT = Path(__file__).resolve().parents[1].parent / "shared" / "fixtures" / "ict-facekit"


def _faces():
    yield pytest.param(None, id="built-in")
    if (KIT / "generic_neutral_mesh.obj").is_file():
        yield pytest.param("ict-facekit", id="ict-facekit")
    else:
        yield pytest.param("ict-facekit", id="ict-facekit", marks=pytest.mark.skip(reason=f"no ICT kit at {KIT}"))


@pytest.fixture(scope="module", params=list(_faces()))
def face(request):
    if request.param:
        mp = pytest.MonkeyPatch()
        mp.setenv("FBA_STUDIO_DATA", str(KIT))
        request.addfinalizer(mp.undo)
    f, rig = load_face_and_rig(request.param)
    d = Deformer(f, rig)
    return d, FaceChecker(d)


def _vec(**vals: float) -> np.ndarray:
    f = np.zeros(68)
    for k, v in vals.items():
        f[fap(k).number - 1] = v
    return f


@pytest.mark.parametrize("up, low", [(300, 0), (600, 0), (1024, 0), (1200, 0), (951, 114), (-300, 0), (0, 300),
                                     (0, -200)])  # fmt: skip
def test_lids_never_enter_the_eyeball(face, up, low):
    d, ck = face
    v = _vec(close_t_l_eyelid=up, close_t_r_eyelid=up, close_b_l_eyelid=low, close_b_r_eyelid=low)
    assert ck.lid_penetration(d.deform(v)) == (0, 0.0)  # was 0.4 mm from close_t 600 on the built-in face


def test_lids_stay_out_of_a_turned_or_thrust_eye(face):
    d, ck = face
    for v in (_vec(close_t_l_eyelid=600, pitch_l_eyeball=-30000), _vec(yaw_l_eyeball=40000, close_t_l_eyelid=300),
              _vec(thrust_l_eyeball=300, close_b_l_eyelid=100)):  # fmt: skip
        assert ck.lid_penetration(d.deform(v))[0] == 0


def test_closed_lids_hide_the_iris_in_the_blink_sample(face):
    from codec.files import load_sequence

    d, ck = face
    seq = load_sequence(SAMPLE)
    closed = int(np.argmax(seq.values[:, fap("close_t_l_eyelid").index]))
    v = np.zeros(68)
    v[2:] = seq.values[closed, 2:]
    assert v[fap("close_t_l_eyelid").index] > 900
    assert ck.iris_showing(d.deform(np.zeros(68))) > 100  # open eyes: the check sees the iris
    assert ck.iris_showing(d.deform(v)) == 0  # the iris showed through the closed lids
    assert ck.iris_showing(d.deform(_vec(close_t_l_eyelid=1024, close_t_r_eyelid=1024))) == 0


def test_lids_follow_the_gaze_in_pitch(face):
    d, _ = face
    fp = d.rig.feature_points
    rest = d.points0
    for pitch, sign, most in ((25000, -1, 1.5), (-25000, 1, 0.8)):  # + looks down (about 14°); up saturates sooner
        pts = d.deform(_vec(pitch_l_eyeball=pitch))
        up, low = pts[fp["3.1"], 1] - rest[fp["3.1"], 1], pts[fp["3.3"], 1] - rest[fp["3.3"], 1]
        assert sign * up > most and sign * low > 0.5, (pitch, up, low)  # mm; the lids stood still
        assert abs(pts[fp["3.2"], 1] - rest[fp["3.2"], 1]) < 1e-9  # the other eye's lid does not follow


def test_eye_surface_is_read_by_direction_not_as_a_sphere():
    rng = np.random.default_rng(3)
    u = rng.normal(size=(4000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = 12.0 + 2.0 * np.clip(u[:, 2], 0, None) ** 8  # a sphere with a cornea's bulge at the front
    s = EyeSurface(u * r[:, None])
    assert s.radius(np.array([[0.0, 0.0, 5.0]]))[0] == pytest.approx(14.0, abs=0.15)
    assert s.radius(np.array([[5.0, 0.0, 0.0]]))[0] == pytest.approx(12.0, abs=0.15)
