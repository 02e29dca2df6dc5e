"""The jaw and the mouth on the default face: a rotation that tears nothing, open mouths without folds,
pressed lips that stop at contact (issue 13)."""

from __future__ import annotations

import numpy as np
import pytest

from codec.faps import fap
from muscles.cli.face import named_pose
from muscles.deform import Deformer
from muscles.faces.mesh import DEFAULT_FACE_PATH
from muscles.jaw import mouth_profile

pytestmark = pytest.mark.skipif(not DEFAULT_FACE_PATH.exists(), reason="default face not generated yet")


@pytest.fixture(scope="module")
def setup():
    from muscles.faces.mesh import load_face
    from muscles.rig_build import build_rig

    face = load_face()
    rig = build_rig(face)
    return face, rig, Deformer(face, rig)


def vec(**values) -> np.ndarray:
    v = np.zeros(68)
    for name, x in values.items():
        v[fap(name).index] = x
    return v


def flipped(face, pts) -> int:
    """Triangles whose normal turned by more than 90° from the neutral face's (a fold)."""
    t = face.triangles

    def normals(p):
        return np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])

    return int((np.einsum("ij,ij->i", normals(pts), normals(face.points)) < 0).sum())


def lip_overlap(d, pts) -> float:
    """How far (mm) the lower lip's rim has passed up through the upper lip's."""
    return float(d._lips.overlap(pts).max())


OPEN = {n: named_pose(n) for n in ("aa", "oh", "E", "ou", "PP", "FF")}
OPEN.update({"open_jaw 600": vec(open_jaw=600), "open_jaw 900": vec(open_jaw=900)})


@pytest.mark.parametrize("name", list(OPEN))
def test_open_mouths_and_visemes_have_no_folds(setup, name):
    face, rig, d = setup
    assert flipped(face, d.deform(OPEN[name])) == 0


def test_the_flip_count_sees_a_fold(setup):
    face, rig, d = setup
    pts = face.points.copy()
    t = face.triangles[1000]
    pts[t[0]] = pts[t[1]] + pts[t[2]] - pts[t[0]]  # mirror one vertex across its opposite edge
    assert flipped(face, pts) >= 1


def test_open_jaw_is_a_rotation_of_the_lower_teeth_and_tongue(setup):
    face, rig, d = setup
    pts = d.deform(vec(open_jaw=600))
    for g in ("teeth_lower", "tongue"):
        ids = face.groups[g]
        a, b = face.points[ids] - face.points[ids].mean(0), pts[ids] - pts[ids].mean(0)
        u, _, vt = np.linalg.svd(b.T @ a)
        R = u @ vt
        assert np.abs(a @ R.T - b).max() < 1e-6  # rigid
        angle = np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))
        assert angle > 3.0, g  # turned, not only moved
        assert abs(R[0, 1]) + abs(R[0, 2]) < 1e-9  # about the left-right axis
    # 2.1 still drops by exactly value x MNS, and goes back as the jaw turns
    v21 = rig.feature_points["2.1"]
    moved = pts[v21] - face.points[v21]
    assert moved[:2] == pytest.approx([0, -600 * rig.fapu.MNS], abs=1e-9)
    assert moved[2] < 0


def test_open_jaw_leaves_the_back_of_the_neck_and_the_skull(setup):
    face, rig, d = setup
    pts = d.deform(vec(open_jaw=900))
    neck = face.groups["neck"]
    back = neck[face.points[neck, 2] < rig.head.pivot[2]]
    assert len(back) > 50
    assert np.abs(pts[back] - face.points[back]).max() == 0.0
    for g in ("nose", "teeth_upper", "eyeball_l", "forehead"):
        assert np.abs(pts[face.groups[g]] - face.points[face.groups[g]]).max() == 0.0, g


def test_the_open_mouth_is_rounded_at_the_corners(setup):
    """The lips' gap shrinks smoothly towards the corners (no box with side walls)."""
    face, rig, d = setup
    pts = d.deform(vec(open_jaw=600))
    up, lo = d._lips.up_rim, d._lips.lo_rim
    x = face.points[lo, 0]
    gap = pts[up, 1] - pts[lo, 1]
    half = 0.5 * abs(face.points[rig.feature_points["2.4"], 0] - face.points[rig.feature_points["2.5"], 0])
    mid = gap[np.abs(x) < 0.2 * half].mean()
    near = gap[np.abs(x) > 0.9 * half]
    assert len(near) and near.max() < 0.6 * mid
    order = np.argsort(np.abs(x))
    assert np.all(np.diff(gap[order][np.abs(x[order]) > 0.3 * half]) < 1e-9)  # only closing towards the corner
    assert mouth_profile(np.array([0.0, half]), 0.0, half).tolist() == [1.0, 0.0]


@pytest.mark.parametrize("name", ["PP", "anger", "sadness", "FF"])
def test_pressed_lips_stop_at_contact(setup, name):
    face, rig, d = setup
    pts = d.deform(named_pose(name))
    assert lip_overlap(d, pts) <= 1e-3  # the rims compared at their x as they are now: a micron left
    d.lip_contact = False
    try:
        raw = d.deform(named_pose(name))
    finally:
        d.lip_contact = True
    if name in ("PP", "anger"):
        assert lip_overlap(d, raw) > 2.0  # without the rule the lower lip passes through (issue 13: 4.6, 5.8 mm)


def test_one_lip_pushed_into_the_other_moves_it_and_keeps_its_own_value(setup):
    face, rig, d = setup
    pts = d.deform(vec(raise_b_midlip=400))
    v23, v22 = rig.feature_points["2.3"], rig.feature_points["2.2"]
    want = 400 * rig.fapu.MNS
    assert pts[v23, 1] - face.points[v23, 1] == pytest.approx(want, rel=0.02)
    assert pts[v22, 1] - face.points[v22, 1] == pytest.approx(want, rel=0.02)  # the upper lip gives way


def test_lips_touching_along_a_slope_are_not_counted_as_crossing(setup):
    """The checker's envelope follows a sloping contact line (sadness lowers the corners, joy raises them);
    1-mm bins counted a sloped contact as crossing (sadness 0.63 mm with the lips in contact)."""
    from muscles.faces.check import FaceChecker

    face, rig, d = setup
    ck = FaceChecker(d)
    pts = face.points.copy()
    lips = np.union1d(face.groups["upper_lip"], face.groups["lower_lip"])
    pts[lips, 1] += 0.8 * np.abs(pts[lips, 0])  # both lips bent down towards the corners, still touching
    assert ck.lip_overlap(pts) <= 0.05
    mid = face.groups["lower_lip"][np.argmin(np.abs(pts[face.groups["lower_lip"], 0]))]
    pts[mid, 1] += 1.0
    assert ck.lip_overlap(pts) > 0.9


@pytest.mark.parametrize("name", ["PP", "anger", "sadness", "FF", "joy"])
def test_the_checker_finds_no_lip_crossing_in_the_libraries_mouths(setup, name):
    from muscles.faces.check import LIP_TOLERANCE, FaceChecker

    face, rig, d = setup
    assert FaceChecker(d).lip_overlap(d.deform(named_pose(name))) <= LIP_TOLERANCE


def sharpest_crease(face, pts, keep) -> float:
    """The sharpest crease (degrees: the bend between neighbouring triangles minus its bend at rest) among the
    triangles whose vertices are all in the mask ``keep``."""
    p0 = face.points
    tri = face.triangles[keep[face.triangles].all(axis=1)]
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    t = np.tile(np.arange(len(tri)), 3)
    o = np.lexsort((e[:, 1], e[:, 0]))
    e, t = e[o], t[o]
    same = np.all(e[1:] == e[:-1], axis=1)
    a, b = t[:-1][same], t[1:][same]

    def bend(p):
        n = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n[a], n[b]), -1.0, 1.0)))

    return float((bend(pts) - bend(p0)).max())


def cheek_crease(face, rig, pts, above=(8.0, 35.0), side=15.0) -> float:
    """The sharpest crease in the skin ``above`` mm over the left mouth corner 8.3 and within ``side`` mm of it
    sideways."""
    rel = face.points - face.points[rig.feature_points["8.3"]]
    keep = np.zeros(len(rel), dtype=bool)
    keep[rig.groups["skin"]] = True
    keep &= (rel[:, 1] > above[0]) & (rel[:, 1] < above[1]) & (np.abs(rel[:, 0]) < side)
    return sharpest_crease(face, pts, keep)


def under_jaw_crease(face, rig, pts) -> float:
    """The sharpest crease in the skin below the chin's crease 2.10, the lips left out: under the jaw and the
    neck, where the jaw's share of a motion falls to the still neck."""
    keep = np.zeros(len(face.points), dtype=bool)
    keep[rig.groups["skin"]] = True
    keep &= face.points[:, 1] < face.points[rig.feature_points["2.10"], 1]
    for g in ("upper_lip", "lower_lip"):
        keep[rig.groups[g]] = False
    return sharpest_crease(face, pts, keep)


def test_a_jaw_that_opens_and_goes_back_bends_the_skin_under_it_smoothly(setup):
    """open_jaw with thrust_jaw −600 (a jaw that turns and goes back, as a real one does) folded the skin where
    the jaw meets the neck (171° at 600): the jaw's share reached 1 a `jaw.JAW_BAND_IN` of 0.5 × its radius
    inside the jaw's border, so all of the motion was taken up in the band below; at a radius in, 44°. Since the
    chin swings back as the jaw opens (`jaw.GLIDE_SHARE`: 8.5 mm at 600), thrust −500 takes it 24 mm back, more
    than −600 did (18 mm), with a crease of 33°; at −600 the jaw's angle below the ear folds (at 900 it did
    before too)."""
    face, rig, d = setup
    pts = d.deform(vec(open_jaw=600, thrust_jaw=-500))
    assert flipped(face, pts) == 0
    assert under_jaw_crease(face, rig, pts) < 65.0


@pytest.mark.parametrize("value", [300, 600])
def test_a_raised_corner_carries_the_cheek_up_without_a_fold(setup, value):
    """A smile's corner raised 300 folded the cheek above it (the mouth's ring ends 1.95·b over the corner): now
    the corner carries the skin out to `deform.CORNER_REACH`, and the cheek bunches smoothly."""
    face, rig, d = setup
    pts = d.deform(vec(raise_l_cornerlip=value))
    assert flipped(face, pts) == 0
    assert cheek_crease(face, rig, pts) < 30.0


def test_an_opening_jaw_swings_the_chin_down_and_back(setup):
    """The jaw turns and its condyles glide half as far as would keep the chin straight below its place
    (`jaw.GLIDE_SHARE`): 2.1 goes down by exactly value × MNS and back by part of that, as a scanned jaw does;
    straight down (before) it went back by nothing, and a pure turn takes it back farther than down here."""
    face, rig, d = setup
    v21 = rig.feature_points["2.1"]
    for value in (300, 600, 1200):
        moved = d.deform(vec(open_jaw=value))[v21] - face.points[v21]
        assert moved[1] == pytest.approx(-value * rig.fapu.MNS, rel=1e-9)
        assert 0.3 < -moved[2] / -moved[1] < 0.7, value
