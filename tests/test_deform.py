"""The deformer: the key invariant for every supported FAP, the knowledge rules, rotations, rebuilds."""

from __future__ import annotations

import numpy as np
import pytest

from codec.faps import FAPS, fap
from muscles.deform import Deformer
from muscles.faces.mesh import DEFAULT_FACE_PATH
from muscles.faces.synthetic import synthetic_face
from muscles.resolve import INNER_OUTER
from muscles.rig_build import build_rig
from muscles.surface import SLIDING_FAPS


def _faces():
    params = [pytest.param("synthetic", id="synthetic")]
    marks = [] if DEFAULT_FACE_PATH.exists() else [pytest.mark.skip(reason="default face not generated yet")]
    params.append(pytest.param("default", id="default", marks=marks))
    return params


_CACHE: dict[str, tuple] = {}


def _setup(kind: str):
    if kind not in _CACHE:
        if kind == "synthetic":
            face = synthetic_face()
        else:
            from muscles.faces.mesh import load_face

            face = load_face()
        rig = build_rig(face)
        _CACHE[kind] = (face, rig, Deformer(face, rig))
    return _CACHE[kind]


@pytest.fixture(params=_faces())
def setup(request):
    return _setup(request.param)


def vec(**values) -> np.ndarray:
    v = np.zeros(68)
    for name, x in values.items():
        v[fap(name).index] = x
    return v


def moved(face, pts, group: str, tol: float = 1e-9) -> float:
    ids = face.groups[group]
    return float(np.abs(pts[ids] - face.points[ids]).max()) if len(ids) else 0.0


LIDS = {19, 20, 21, 22}
DEPTH_FOLLOWS = LIDS | set(SLIDING_FAPS)  # the lids, and the lip corners' sideways FAPs


def planar(d, f, vec: np.ndarray) -> np.ndarray:
    """``vec`` as the key invariant compares it for FAP ``f``: whole, or without its depth where by design the
    depth follows the face: a lid's the eyeball, a lip corner's the skin it slides over (`muscles.surface`),
    the chin's the jaw's turn (`muscles.jaw`)."""
    return vec[:2] if f.number in DEPTH_FOLLOWS or (f.number == 3 and d._jaw is not None) else vec
SPECIAL = {27, 28, 29, 30}


def test_every_low_level_fap_is_supported_or_says_why(setup):
    face, rig, d = setup
    for f in FAPS[2:]:
        assert (f.number in d.supported_faps) != (f.number in d.unsupported_faps)
    for n, why in d.unsupported_faps.items():
        assert isinstance(why, str) and len(why) > 10, (n, why)


def test_key_invariant_for_every_supported_translation_fap(setup):
    """A FAP value v moves its own feature point by v × FAPU × direction, within 2%."""
    face, rig, d = setup
    checked = 0
    for f in FAPS[2:]:
        if f.number not in d.supported_faps or f.is_rotation or f.number in SPECIAL:
            continue
        for sign in (1, -1) if f.bidirectional else (1,):
            v = np.zeros(68)
            val = sign * 0.3 * f.max_value
            v[f.index] = val
            pts = d.deform(v)
            vid = rig.feature_points[f.feature_point]
            disp = pts[vid] - face.points[vid]
            want = val * rig.fapu[f.unit] * f.direction
            assert np.linalg.norm(planar(d, f, disp - want)) <= 0.02 * np.linalg.norm(want), (f.name, disp, want)
            checked += 1
    assert checked >= 40


def test_a_lip_fap_sent_alone_moves_its_inner_or_outer_counterpart_with_it(setup):
    """A zero inner/outer lip FAP takes its counterpart's value (Xface's fill-in): both contours' points move
    by value × FAPU; a counterpart that is sent keeps its own value; ``couple=False`` moves the FAP alone."""
    face, rig, d = setup
    checked = 0
    for a, b in INNER_OUTER.items():
        fa, fb = fap(a), fap(b)
        if not {a, b} <= d.supported_faps:
            continue
        val = 0.1 * fa.max_value
        for alone, other in ((fa, fb), (fb, fa)):
            v = np.zeros(68)
            v[alone.index] = val
            both = v.copy()
            both[other.index] = val
            np.testing.assert_array_equal(d.deform(v), d.deform(both))
            vid = rig.feature_points[other.feature_point]
            want = val * rig.fapu[other.unit] * other.direction
            size = 0.02 * np.linalg.norm(want)
            assert np.linalg.norm(planar(d, other, d.deform(v)[vid] - face.points[vid] - want)) <= size, other.name
            apart = d.deform(v, couple=False)[vid] - face.points[vid]
            assert np.linalg.norm(planar(d, other, apart - want)) > 5 * size, other.name  # not moved as its own
            sent = v.copy()
            sent[other.index] = -0.5 * val
            got = d.deform(sent)[vid] - face.points[vid]
            assert np.linalg.norm(planar(d, other, got + 0.5 * want)) <= size, other.name
            checked += 1
    assert checked >= 16


def test_eyeball_rotations_turn_the_gaze_by_the_fap_angle(setup):
    face, rig, d = setup
    for name, key, fp, axis, sign in (("yaw_l_eyeball", "eye_l", "3.5", 0, 1), ("yaw_r_eyeball", "eye_r", "3.6", 0, 1),
                                      ("pitch_l_eyeball", "eye_l", "3.5", 1, -1)):  # fmt: skip
        f = fap(name)
        if f.number not in d.supported_faps:
            continue
        val = 20000  # 0.2 rad
        pts = d.deform(vec(**{name: val}))
        pivot = rig.eyes[key].pivot
        g0 = face.points[rig.feature_points[fp]] - pivot
        g1 = pts[rig.feature_points[fp]] - pivot
        angle = np.arccos(np.clip(g0 @ g1 / np.linalg.norm(g0) / np.linalg.norm(g1), -1, 1))
        assert angle == pytest.approx(val * 1e-5, rel=0.02)
        assert np.sign(g1[axis] - g0[axis]) == sign  # yaw: to the face's left; pitch: down
        # rigid: the eyeball's vertices keep their distance to the pivot
        ids = np.concatenate([rig.groups[g] for g in rig.eyes[key].groups])
        assert np.allclose(np.linalg.norm(pts[ids] - pivot, axis=1), np.linalg.norm(face.points[ids] - pivot, axis=1))


def test_head_rotation_is_rigid_above_the_neck_and_fades_down_it(setup):
    face, rig, d = setup
    if 49 not in d.supported_faps:
        pytest.skip("no head pivot")
    val = 30000  # 0.3 rad of yaw
    pts = d.deform(vec(head_yaw=val))
    c = rig.head.pivot
    nose = rig.feature_points["9.3"]
    a0, a1 = face.points[nose] - c, pts[nose] - c
    ang = np.arctan2(a1[0], a1[2]) - np.arctan2(a0[0], a0[2])
    assert ang == pytest.approx(val * 1e-5, rel=0.02)  # positive yaw turns the face to its left (+x)
    neck = face.groups["neck"]
    disp = np.linalg.norm(pts[neck] - face.points[neck], axis=1)
    assert disp.min() < 0.05 * disp.max()  # the bottom of the neck stays put


def test_head_matrix_matches_the_rigid_part_of_the_head_rotation(setup):
    face, rig, d = setup
    v = vec(head_pitch=9000, head_yaw=-12000, head_roll=7000, open_jaw=300)
    full = d.deform(v)
    local = d.deform(v, head=False)
    m = d.head_matrix(v)
    above = np.nonzero(d.weights("head_yaw") == 1.0)[0]
    moved_by_matrix = local[above] @ m[:3, :3].T + m[:3, 3]
    assert np.allclose(moved_by_matrix, full[above], atol=1e-9)
    assert np.allclose(d.head_matrix(np.zeros(68)), np.eye(4))


def test_pupil_dilation_and_eyeball_thrust(setup):
    face, rig, d = setup
    pupil = face.groups["pupil_l"]
    axis_pt = face.points[rig.feature_points["3.5"]]
    pivot = rig.eyes["eye_l"].pivot
    gaze = (axis_pt - pivot) / np.linalg.norm(axis_pt - pivot)

    def radius(p):
        rel = p[pupil] - pivot
        return np.linalg.norm(rel - np.outer(rel @ gaze, gaze), axis=1).max()

    val = 200
    pts = d.deform(vec(dilate_l_pupil=val))
    assert radius(pts) - radius(face.points) == pytest.approx(val * rig.fapu.IRISD / 2, rel=0.02)
    assert moved(face, pts, "pupil_r") == 0.0
    pts = d.deform(vec(thrust_l_eyeball=val))
    shift = pts[rig.feature_points["3.5"]] - axis_pt
    assert shift == pytest.approx([0, 0, val * rig.fapu.ES], abs=1e-9)


def test_open_jaw_moves_lower_lip_and_chin_not_the_upper_lips_middle_or_nose(setup):
    face, rig, d = setup
    pts = d.deform(vec(open_jaw=800))
    drop = 800 * rig.fapu.MNS
    # the middle of the upper lip stays (its ends near the corners go part of the way: a rounded opening)
    up = face.groups["upper_lip"]
    corners = face.points[[rig.feature_points["2.4"], rig.feature_points["2.5"]], 0]
    middle = up[np.abs(face.points[up, 0] - corners.mean()) < 0.15 * abs(corners[0] - corners[1])]
    assert np.abs(pts[middle] - face.points[middle]).max() < 0.02 * drop
    assert moved(face, pts, "nose") == 0.0
    low = face.groups["lower_lip"]
    chin = face.groups["chin"]
    # the jaw turns on its joint: the chin drops most, the lower lip a good part of that
    assert np.median(face.points[chin, 1] - pts[chin, 1]) > 0.7 * drop
    assert np.median(face.points[low, 1] - pts[low, 1]) > 0.5 * drop


def test_open_jaw_drops_the_mouth_corners_by_about_half(setup):
    face, rig, d = setup
    pts = d.deform(vec(open_jaw=800))
    drop = {fp: face.points[rig.feature_points[fp], 1] - pts[rig.feature_points[fp], 1] for fp in ("2.3", "8.3", "8.4")}
    for corner in ("8.3", "8.4"):
        assert 0.3 * drop["2.3"] < drop[corner] < 0.7 * drop["2.3"], drop


def test_eyelid_faps_leave_the_brows_alone(setup):
    face, rig, d = setup
    for name, brow in (("close_t_l_eyelid", "brow_l"), ("close_t_r_eyelid", "brow_r"), ("close_b_l_eyelid", "brow_l")):
        pts = d.deform(vec(**{name: 1000}))
        assert moved(face, pts, brow) == 0.0, name
        assert moved(face, pts, "eyeball_l") == 0.0 and moved(face, pts, "iris_l") == 0.0


def test_eyebrow_faps_do_not_move_the_eyelids(setup):
    face, rig, d = setup
    for name, side in (("raise_l_i_eyebrow", "l"), ("raise_l_m_eyebrow", "l"), ("raise_r_o_eyebrow", "r"),
                       ("squeeze_l_eyebrow", "l")):  # fmt: skip
        pts = d.deform(vec(**{name: 600}))
        assert moved(face, pts, f"brow_{side}") > 0.5
        assert moved(face, pts, f"eyelid_upper_{side}") == 0.0, name
        assert moved(face, pts, f"eyelid_lower_{side}") == 0.0, name


def test_upper_lip_does_not_follow_the_lower_lip_faps(setup):
    """The muscles' reach; a lip raised into the other pushes it only through the contact rule (test_mouth). The
    lip pushes are the exception, by design: they move both lips alike towards the corners (the test below)."""
    face, rig, d = setup
    d.lip_contact = False
    try:
        _lips_apart(face, d)
    finally:
        d.lip_contact = True


def _lips_apart(face, d):
    from muscles.lips import joined_sheet

    # where triangles join the lips (the synthetic face's corners) they shear as one sheet (muscles.lips.blend_web)
    sheet = joined_sheet(face.points, np.asarray(face.triangles), d.mask("upper_lip"), d.mask("lower_lip"))
    upper = np.setdiff1d(face.groups["upper_lip"], np.nonzero(sheet)[0])
    lower = np.setdiff1d(face.groups["lower_lip"], np.nonzero(sheet)[0])
    for name in ("raise_b_midlip", "raise_b_lip_lm", "raise_b_midlip_o", "raise_b_lip_rm_o"):
        pts = d.deform(vec(**{name: 300}))
        assert moved(face, pts, "lower_lip") > 0.3, name
        assert np.abs(pts[upper] - face.points[upper]).max() == 0.0, name
    for name in ("lower_t_midlip", "lower_t_midlip_o", "lower_t_lip_lm_o"):
        pts = d.deform(vec(**{name: 300}))
        assert moved(face, pts, "upper_lip") > 0.3, name
        assert np.abs(pts[lower] - face.points[lower]).max() == 0.0, name


def test_equal_values_along_a_contour_move_it_evenly(setup):
    """Inner and outer lip FAPs (and a brow's three points) share out, so streams that send all of them
    with one value move the lip and brow by that value, not by the sum of overlapping influences."""
    face, rig, d = setup
    val = 200
    outer = dict.fromkeys(["lower_t_midlip_o", "lower_t_lip_lm_o", "lower_t_lip_rm_o"], val)
    inner = dict.fromkeys(["lower_t_midlip", "lower_t_lip_lm", "lower_t_lip_rm"], val)
    pts = d.deform(vec(**outer, **inner))
    lip = face.groups["upper_lip"]
    x = face.points[lip, 0]
    mid = lip[np.abs(x) < 0.25 * 1024 * rig.fapu.MW]
    dy = face.points[mid, 1] - pts[mid, 1]
    assert dy.max() <= val * rig.fapu.MNS * 1.02
    assert np.median(dy) >= val * rig.fapu.MNS * 0.8
    brow = dict.fromkeys(["raise_l_i_eyebrow", "raise_l_m_eyebrow", "raise_l_o_eyebrow"], val)
    pts = d.deform(vec(**brow))
    up = pts[face.groups["brow_l"], 1] - face.points[face.groups["brow_l"], 1]
    assert up.max() <= val * rig.fapu.ENS * 1.02
    assert np.median(up) >= val * rig.fapu.ENS * 0.7  # the brow's lower edge fades towards the eyelid


def test_the_back_of_the_head_never_moves(setup):
    face, rig, d = setup
    v = np.zeros(68)
    for f in FAPS[2:]:
        if f.number in d.supported_faps and not 48 <= f.number <= 50:
            v[f.index] = f.max_value * 0.5
    pts = d.deform(v)
    behind = rig.head.pivot[2] - 0.25 * 1024 * rig.fapu.ES  # well behind the top of the spine (7.1)
    back = np.nonzero(face.points[:, 2] < behind)[0]
    assert len(back) > 100
    assert np.abs(pts[back] - face.points[back]).max() == 0.0


def test_linear_part_superposes_and_scales(setup):
    face, rig, d = setup
    a, b = vec(open_jaw=300, raise_l_cornerlip_o=100), vec(raise_l_i_eyebrow=200, stretch_l_nose=100)
    da, db = d.displacement(a), d.displacement(b)
    assert np.allclose(d.displacement(a + b), da + db)
    assert np.allclose(d.displacement(2 * a), 2 * da)
    assert np.array_equal(d.deform(np.zeros(68)), face.points)


def test_high_level_slots_are_ignored_and_bad_shapes_rejected(setup):
    face, rig, d = setup
    v = np.zeros(68)
    v[0], v[1] = 5, 3
    assert np.array_equal(d.deform(v), face.points)
    with pytest.raises(ValueError, match="68"):
        d.deform(np.zeros(66))


def test_weights_for_heat_maps(setup):
    face, rig, d = setup
    w = d.weights("brow_l_inner")
    assert w.shape == (face.n_vertices,) and w.max() == pytest.approx(1.0) and w.min() == 0.0
    assert w[rig.feature_points["4.1"]] == pytest.approx(1.0)
    wf = d.weights(31)
    assert np.allclose(wf, d.weights("raise_l_i_eyebrow"))
    assert wf[face.groups["eyelid_upper_l"]].max() == 0.0
    assert d.weights("yaw_l_eyeball")[face.groups["pupil_l"]].min() == 1.0


def test_update_muscle_rebuilds_only_that_muscles_faps():
    face = synthetic_face()
    rig = build_rig(face)
    d = Deformer(face, rig)
    before = d.matrix.copy()
    w_before = d.weights("chin").copy()
    rig.muscle("chin").radius *= 1.5
    d.update_muscle("chin")
    changed = np.nonzero(np.abs(d.matrix - before).sum(axis=0))[1]
    assert changed.tolist() == [fap("depress_chin").index]
    assert d.weights("chin").sum() > w_before.sum()
    # the same change through a fresh deformer gives the same matrix
    fresh = Deformer(face, rig)
    assert abs(fresh.matrix - d.matrix).max() < 1e-12


def test_update_orbicular_muscle_changes_its_reach():
    face = synthetic_face()
    rig = build_rig(face)
    d = Deformer(face, rig)
    m = rig.muscle("eyelid_upper_l")
    before = d.weights("eyelid_upper_l").copy()
    m.outer_ratio = 1.5
    d.update_muscle("eyelid_upper_l")
    after = d.weights("eyelid_upper_l")
    assert (after > 0).sum() < (before > 0).sum()
    assert after[rig.feature_points["3.1"]] == pytest.approx(1.0, abs=1e-3)


def test_missing_feature_point_makes_its_faps_unsupported():
    face = synthetic_face()
    vid = face.feature_points.pop("9.3")
    face.missing["9.3"] = "test: no nose tip"
    rig = build_rig(face)
    d = Deformer(face, rig)
    assert 63 in d.unsupported_faps and "9.3" in d.unsupported_faps[63]
    assert 64 in d.unsupported_faps
    assert 61 in d.supported_faps
    pts = d.deform(vec(raise_nose=500))
    assert np.array_equal(pts[vid], face.points[vid])


def test_deformer_rejects_a_rig_of_another_face():
    face = synthetic_face()
    rig = build_rig(face)
    rig.n_vertices += 1
    from muscles.rig import RigError

    with pytest.raises(RigError, match="vertices"):
        Deformer(face, rig)


def test_fap_directions_are_the_papers_quadrant_signs(setup):
    """Positive corner stretches expand the mouth ellipse and positive lid closings contract the eye's:
    the FAP table's +dir equals quadrant_signs of the control point times the sign of the expansion."""
    from muscles.model import quadrant_signs

    face, rig, d = setup
    cases = [
        ("mouth_upper", "stretch_l_cornerlip_o", "8.3", 0, +1),
        ("mouth_upper", "stretch_r_cornerlip_o", "8.4", 0, +1),
        ("mouth_upper", "lower_t_midlip_o", "8.1", 1, -1),
        ("mouth_lower", "raise_b_midlip_o", "8.2", 1, -1),
        ("eyelid_upper_l", "close_t_l_eyelid", "3.1", 1, -1),
        ("eyelid_lower_r", "close_b_r_eyelid", "3.4", 1, -1),
    ]
    for muscle, name, fp, axis, expansion in cases:
        m = rig.muscle(muscle)
        x, y, _ = d.orbicular_coordinates(m)
        vid = rig.feature_points[fp]
        signs = quadrant_signs(x[vid], y[vid])
        local_dir = m.frame[axis] @ fap(name).direction  # the FAP's direction along the ellipse's axis
        assert np.sign(local_dir) == signs[axis] * expansion, (muscle, name)


def test_lids_closed_by_their_full_height_meet_across_the_eye(setup):
    """Along the margin a lid moves by Δ·sin θ, like its ellipse contracting: lids that together travel the
    iris diameter (IRISD0 = 1024 IRISD units) meet all across the eye, not only in the middle (where their
    margins lie on the ellipse; where not, tests/test_lids.py's inner corner)."""
    face, rig, d = setup
    pts = d.deform(vec(close_t_l_eyelid=700, close_b_l_eyelid=324))
    m = rig.muscle("eyelid_upper_l")
    x, y, _ = d.orbicular_coordinates(m)
    dn = (x / m.a) ** 2 + (y / m.b) ** 2

    def margin(group, sign):
        # each column's edge nearest the other lid, where it lies on the ellipse (near the built-in face's inner
        # corner the lower lid lies 2-3 mm above it: the ellipse's vertices there are the skin below the lid)
        ids = face.groups[group]
        ids = ids[(dn[ids] < 2.0) & (np.abs(x[ids]) < 0.75 * m.a)]
        col = np.round(x[ids] / (0.1 * m.a))
        edge = [c[np.argmin(sign * y[c])] for c in (ids[col == k] for k in np.unique(col))]
        return np.array([v for v in edge if abs(dn[v] - 1.0) < 0.2])

    up, low = margin("eyelid_upper_l", 1.0), margin("eyelid_lower_l", -1.0)
    assert len(up) >= 4 and len(low) >= 4
    frame_y = m.frame[1]
    for v in up:
        nearest = low[np.argmin(np.abs(x[low] - x[v]))]
        gap = (pts[v] - pts[nearest]) @ frame_y
        assert abs(gap) < 0.25 * rig.fapu.IRISD * 1024, (x[v], gap)


def test_the_lip_pushes_move_each_lip_apart_in_the_middle_and_both_alike_at_the_corners(setup):
    """push_t/b_lip move the lips as a band (`model.lip_push_share`): in the middle of the mouth each its own lip
    whole, at and beyond the corners both lips and the cheek by half each, so two different pushes (a pucker
    pushes the upper lip farther) never pull a corner apart; around the band the skin follows by its distance;
    each point moves by the FAP's value."""
    face, rig, d = setup
    wt, wb = d.weights(fap("push_t_lip").number), d.weights(fap("push_b_lip").number)
    p = d.points0
    up, lo = d.mask("upper_lip"), d.mask("lower_lip")
    corner = min(abs(float(p[rig.feature_points[c], 0])) for c in ("2.4", "2.5"))
    x = np.abs(p[:, 0])
    middle = x < 0.4 * corner
    # (a few lip vertices where the lips' sheets join are blended with their neighbours: `lips.blend_web`)
    assert wt[up & middle].min() > 0.95 and wb[lo & middle].min() > 0.95
    assert wt[lo & middle].max() < 0.05 and wb[up & middle].max() < 0.05
    beyond = x > max(abs(float(p[rig.feature_points[c], 0])) for c in ("2.4", "2.5"))
    assert (beyond & (wt > 0.05)).sum() > 10
    np.testing.assert_allclose(wt[beyond], wb[beyond])  # the corners and the cheek: one motion for both
    np.testing.assert_allclose((wt + wb)[up | lo], 1.0, atol=0.05)  # the band: the two shares make the whole
    assert (wt + wb).max() <= 1.0 + 1e-12
    skin = ~up & ~lo & middle & (wt > 0)
    assert skin.sum() > 10 and wt[skin].max() < 1.0  # skin around the band follows it, less than the lip
    for name in ("push_t_lip", "push_b_lip"):
        assert d.weights(fap(name).number)[rig.feature_points[fap(name).feature_point]] == pytest.approx(1.0)


def test_a_pucker_pushing_one_lip_farther_keeps_the_corners_together(setup):
    """Different pushes on the two lips move the two lips' vertices nearest each corner alike (within 5% of the
    pushes' difference): no corner opens or folds."""
    face, rig, d = setup
    moved_by = d.deform(vec(push_t_lip=300, push_b_lip=-160)) - d.points0
    apart = moved_by[rig.feature_points["2.2"], 2] - moved_by[rig.feature_points["2.3"], 2]
    assert apart > 5.0
    p = d.points0
    for c in ("2.4", "2.5"):
        dist = np.linalg.norm(p - p[rig.feature_points[c]], axis=1)
        near = [np.flatnonzero(d.mask(g))[np.argmin(dist[d.mask(g)])] for g in ("upper_lip", "lower_lip")]
        spread = abs(moved_by[near[0], 2] - moved_by[near[1], 2])
        assert spread < 0.05 * apart, (c, spread, apart)


def test_a_corner_drawn_sideways_draws_its_lip_along_evenly(setup):
    """A corner's stretch moves the lip sideways in proportion to the distance from the lip's middle
    (`model.sideways_share`), not all within the last third of the lip: drawn in (CH, ou), the hats had
    squeezed the skin beside each corner into a vertical crease."""
    face, rig, d = setup
    for name, corner in (("stretch_l_cornerlip", "2.4"), ("stretch_l_cornerlip_o", "8.3")):
        f = fap(name)
        pts = d.deform(vec(**{name: -100}), head=False)
        p = d.points0
        dx = pts[:, 0] - p[:, 0]
        c = rig.feature_points[corner]
        mid = float(p[rig.feature_points["2.2"], 0])
        span = float(p[c, 0]) - mid
        lip = np.zeros(d.n, dtype=bool)
        lip[face.groups["upper_lip"]] = True
        lip[face.groups["lower_lip"]] = True
        t = (p[:, 0] - mid) / span
        slit = p[rig.feature_points["2.2"], 1] + t * (p[c, 1] - p[rig.feature_points["2.2"], 1])
        # the lips' front near the slit (not their sleeve into the mouth, nor their edge beyond the ring)
        inner = lip & (t > 0.15) & (t < 0.85) & (p[:, 2] > p[c, 2] - 3.0) & (np.abs(p[:, 1] - slit) < 5.0)
        assert inner.sum() > 10
        share = dx[inner] / dx[c]
        assert dx[c] == pytest.approx(-100 * rig.fapu[f.unit], rel=0.02)
        # in proportion to the distance from the middle (the hats gave the lm point's place 0)
        assert np.abs(share - t[inner]).max() < 0.15, (name, np.abs(share - t[inner]).max())
