"""The mouth on the ICT-FaceKit head (issue 13): its lips are apart at rest, roll into the mouth and are joined
by triangles towards the corners, so the rims, the jaw's shares and the lip contact are found on its own
geometry. The kit's files are read from ``../shared/fixtures/ict-facekit``; the tests skip, saying why, where
that folder is absent."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codec.faps import fap
from muscles.cli.face import named_pose

KIT_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "fixtures" / "ict-facekit"
OBJ = KIT_DIR / "generic_neutral_mesh.obj"
pytestmark = pytest.mark.skipif(not OBJ.is_file(), reason=f"ICT-FaceKit fixtures not found at {KIT_DIR}")


@pytest.fixture(scope="module")
def ict(tmp_path_factory):
    from muscles.deform import Deformer
    from muscles.faces.check import FaceChecker
    from muscles.rig_build import load_face_and_rig

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
        mp.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("cache")))
        face, rig = load_face_and_rig("ict-facekit")
        d = Deformer(face, rig)
        yield face, rig, d, FaceChecker(d)


def vec(**values) -> np.ndarray:
    v = np.zeros(68)
    for name, x in values.items():
        v[fap(name).index] = x
    return v


def test_the_lips_are_split_where_the_mesh_is_open_between_them(ict):
    """Split by height, each lip's inner surface near the corners went to the other lip (its muscles then pulled
    that sheet apart: folds), and triangles joined the two lip groups from 12 mm beside the middle on; split
    where the mesh is open (muscles.faces.ict.split_at_the_slit), only the last 3 mm before each corner join."""
    face, rig, d, _ = ict
    tris = np.asarray(face.triangles)
    up, lo = d.mask("upper_lip"), d.mask("lower_lip")
    mixed = up[tris].any(axis=1) & lo[tris].any(axis=1)
    corners = face.points[[rig.feature_points["2.4"], rig.feature_points["2.5"]]]
    near = np.linalg.norm(face.points[tris[mixed]].mean(axis=1)[:, None] - corners[None], axis=2).min(axis=1)
    assert near.max() < 3.5
    assert not (up & lo).any()


def test_the_rims_are_each_lips_edge(ict):
    """Each rim runs along its lip's edge, next to the other lip (binned picks mixed in vertices of the lips'
    outer faces, 4-9 mm from the other lip, and the contact rule then crumpled the upper lip)."""
    from scipy.spatial import cKDTree

    face, rig, d, _ = ict
    lips = d._lips
    assert lips.kind == "paths"
    p = face.points
    for rim, other in ((lips.up_rim, "lower_lip"), (lips.lo_rim, "upper_lip")):
        dist, _ = cKDTree(p[rig.groups[other]]).query(p[rim])
        assert dist.max() < 1.6, dist.max()
        span = p[rim, 0]  # from corner to corner
        assert span.min() <= p[rig.feature_points["2.5"], 0] + 1e-9
        assert span.max() >= p[rig.feature_points["2.4"], 0] - 1e-9
    # the slit is open in the middle and closed (the lips joined by triangles) towards the corners
    x0, x1 = lips.open_x
    assert p[rig.feature_points["2.5"], 0] < x0 < 0 < x1 < p[rig.feature_points["2.4"], 0]


@pytest.mark.parametrize(
    "name",
    ["open_jaw 600", "aa", "E", "ih", "TH", "DD", "kk", "nn", "PP", "FF", "disgust", "anger", "sadness", "surprise",
     "joy", "RR", "corners up 200", "CH", "oh", "ou"],  # fmt: skip
)
def test_open_and_pressed_mouths_do_not_fold(ict, name):
    """Before: the outer corners 8.3/8.4 were held at half the jaw's motion as lone points among skin that hardly
    moved, which folded the corner in every viseme that opens the jaw; PP's contact crumpled the upper lip.
    joy, RR and corners up 200 folded 2 triangles at the inner corners (the joined sheet's blend, `blend_web`).
    CH, oh and ou folded 2 there: the outer corner's share was taken at each vertex's own x (`between_contours`),
    and the kept disc around the inner corner cut through the kit's cluster of tiny triangles (`FP_KEEP`)."""
    face, rig, d, ck = ict
    corners = dict.fromkeys(["raise_l_cornerlip", "raise_r_cornerlip", "raise_l_cornerlip_o", "raise_r_cornerlip_o"],
                            200)  # fmt: skip
    v = {"open_jaw 600": vec(open_jaw=600), "corners up 200": vec(**corners)}.get(name)
    v = named_pose(name) if v is None else v
    assert ck.defects(d.deform(v)).flipped == 0


def test_sadness_keeps_the_lips_apart(ict):
    """sadness' lower lip reached 0.06 mm into the upper one (the tolerance is 0.05), where neither lip is pushed:
    the blend's 1/length weights wobbled there; cotangent weights (`cotan_laplacian`) do not."""
    from muscles.faces.check import LIP_TOLERANCE

    face, rig, d, ck = ict
    v = named_pose("sadness")
    assert ck.lip_overlap(d.deform(v, head=False)) <= LIP_TOLERANCE


def test_the_inner_corner_moves_as_one_point(ict):
    """The mouth corner is one point: the vertices a few hundredths of a millimetre from the inner corner 2.4 (the
    kit's corner is a cluster of them, from both lips) move with it. Pinned alone in the joined sheet's blend, the
    corner moved 2.5% further than a vertex 0.06 mm beside it and 5% further than those 0.2 mm away (with the
    corners stretched 190, 0.5 mm over 0.2 mm: joy's flipped triangles)."""
    face, rig, d, ck = ict
    fps = rig.feature_points
    for side, c in (("l", fps["2.4"]), ("r", fps["2.5"])):
        pts = d.deform(vec(**{f"stretch_{side}_cornerlip": 190, f"stretch_{side}_cornerlip_o": 190}))
        moved = np.linalg.norm(pts - face.points, axis=1)
        near = np.nonzero(np.linalg.norm(face.points - face.points[c], axis=1) < 0.25)[0]
        assert len(near) >= 3
        assert np.abs(moved[near] / moved[c] - 1.0).max() < 0.02, side


def test_pushing_the_lower_lip_leaves_the_skin_above_the_upper_lip(ict):
    """push_b_lip reached the skin between the upper lip and the nose (12 mm from 2.3, in its radius; the upper lip
    between them is excluded) and pushed it 4.5 mm forward at ou's 360 while the upper lip stayed: 4 flipped
    triangles above 8.1. Now a push moves the lips as a band (`model.lip_push_share`): above the upper lip's
    middle push_b_lip moves nothing; towards the corners the skin above moves with the upper lip under it, and
    no triangle flips."""
    from muscles.model import PUSH_SHARED_FROM

    face, rig, d, ck = ict
    p = face.points
    top, nose = p[rig.feature_points["8.1"]], p[rig.feature_points["9.15"]]
    middle = PUSH_SHARED_FROM * abs(p[rig.feature_points["2.4"], 0])
    inside = (np.abs(p[:, 0]) < middle) & (p[:, 2] > top[2] - 10)
    above = np.nonzero((p[:, 1] > top[1]) & (p[:, 1] < nose[1]) & inside)[0]
    assert len(above) > 20
    pts = d.deform(vec(push_b_lip=360))
    assert np.abs(pts[above] - p[above]).max() < 1e-9
    assert np.abs(pts[rig.feature_points["2.3"]] - p[rig.feature_points["2.3"]]).max() > 1.0
    assert ck.defects(pts).flipped == 0


def test_the_open_mouth_is_rounded_at_the_corners(ict):
    """The upper lip's rim goes down with the jaw towards the corners (before, the whole upper lip stayed and the
    opening was a box with skin walls at the corners); its middle stays, the corners go about half-way."""
    face, rig, d, _ = ict
    pts = d.deform(vec(open_jaw=600))
    fps = rig.feature_points
    drop = face.points[:, 1] - pts[:, 1]
    full = drop[fps["2.3"]]
    assert abs(drop[fps["2.2"]]) < 0.02 * full
    for corner in ("2.4", "2.5", "8.3", "8.4"):
        assert 0.3 * full < drop[fps[corner]] < 0.7 * full, corner
    up = d._lips.up_rim
    x0, x1 = d._lips.open_x
    t = np.abs(face.points[up, 0]) / (0.5 * (x1 - x0))
    side = up[(t > 0.6) & (t < 0.95)]
    assert len(side) and np.all(drop[side] > 0.1 * full)


def _crossings(pts, lower_edges, upper_tris) -> int:
    """How many lower-lip edges pass through an upper-lip triangle (Möller–Trumbore, shared vertices left out)."""
    return len(_crossing_pairs(pts, lower_edges, upper_tris))


def _crossing_pairs(pts, lower_edges, upper_tris) -> set:
    """(lower-lip edge, upper-lip triangle) index pairs where the edge passes through the triangle."""
    a, b = pts[lower_edges[:, 0]], pts[lower_edges[:, 1]]
    v0, v1, v2 = (pts[upper_tris[:, i]] for i in range(3))
    tlo, thi = np.minimum(np.minimum(v0, v1), v2), np.maximum(np.maximum(v0, v1), v2)
    hits = set()
    for i in range(len(lower_edges)):
        c = np.nonzero(np.all(thi >= np.minimum(a[i], b[i]), 1) & np.all(tlo <= np.maximum(a[i], b[i]), 1))[0]
        c = c[~np.isin(upper_tris[c], lower_edges[i]).any(axis=1)]
        if not len(c):
            continue
        d, e1, e2, s = b[i] - a[i], v1[c] - v0[c], v2[c] - v0[c], a[i] - v0[c]
        h = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, h)
        f = 1.0 / np.where(np.abs(det) > 1e-12, det, np.inf)
        u = f * np.einsum("ij,ij->i", s, h)
        q = np.cross(s, e1)
        v, t = f * (q @ d), f * np.einsum("ij,ij->i", e2, q)
        hits |= {(i, int(j)) for j in c[(u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (t <= 1) & (f != 0)]}
    return hits


@pytest.mark.parametrize("name", ["surprise", "oh", "aa", "FF", "anger"])
def test_the_lip_check_reads_the_joined_corners_as_one_sheet(ict, name):
    """At its corners the ICT head's lips are joined by triangles: once the corners move sideways, comparing
    heights at one x there compared the sheet with itself (surprise, oh: 1.0 mm "through" each other) although no
    edge of one lip passes through the other. The check now leaves that part to the flip count; FF's lower lip,
    pressed up into the upper one (0.95 mm through it before), stops at contact. Beside the corners the upper lip
    hangs in front of the lower one: anger's lower lip rose 0.16 mm above the upper lip's lowest point there,
    behind it and 0.05 mm clear of its surface; the check counts only a vertex that passes through that surface."""
    from muscles.faces.check import LIP_TOLERANCE

    face, rig, d, ck = ict
    v = vec(open_jaw=600) if name == "open_jaw 600" else named_pose(name)
    tris = np.asarray(face.triangles)
    up, lo = d.mask("upper_lip")[tris].all(axis=1), d.mask("lower_lip")[tris].all(axis=1)
    e = tris[lo][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    edges = np.unique(np.sort(e, axis=1), axis=0)
    pts = d.deform(v, head=False)
    # the kit's own mesh has 20 lower-lip edges through upper-lip triangles at rest, 3-6 mm from the corners
    # (where the lips are joined): what counts is a crossing the pose adds, away from those
    mid = face.points[edges].mean(axis=1)
    rest = mid[[i for i, _ in _crossing_pairs(face.points, edges, tris[up])]]
    posed = mid[[i for i, _ in _crossing_pairs(pts, edges, tris[up])]]
    assert len(rest) > 0
    assert not len(posed) or np.linalg.norm(posed[:, None] - rest[None], axis=2).min(axis=1).max() < 1.0
    assert ck.lip_overlap(pts) <= LIP_TOLERANCE


def test_the_crossing_count_sees_lips_through_each_other(ict):
    face, rig, d, ck = ict
    tris = np.asarray(face.triangles)
    up, lo = d.mask("upper_lip")[tris].all(axis=1), d.mask("lower_lip")[tris].all(axis=1)
    edges = np.unique(np.sort(tris[lo][:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    pts = face.points.copy()
    pts[d.mask("lower_lip"), 1] += 3.0  # the lower lip lifted through the upper one
    assert _crossings(pts, edges, tris[up]) > 0
    assert ck.lip_overlap(pts) > 1.0


@pytest.mark.parametrize(
    "fap_name, value", [("push_b_lip", -160), ("raise_b_lip_lm_o", 221), ("raise_b_lip_rm_o", 221)]
)
def test_one_lips_faps_shear_the_joined_corners_as_one_sheet(ict, fap_name, value):
    """Towards the corners triangles join the lips; one lip's FAP moved only that lip's vertices of the joined
    sheet and turned its triangles over (push_b_lip -160: 2, raise_b_lip_lm_o 221: 6 flipped triangles, at the
    library's values). Blended over the sheet (`muscles.lips.blend_web`), the lip's feature point still moves
    by the full value."""
    face, rig, d, ck = ict
    v = vec(**{fap_name: value})
    pts = d.deform(v)
    assert ck.defects(pts).flipped == 0
    f = fap(fap_name)
    assert f.number in d.supported_faps


def test_one_facing_lookup_per_frame_gives_what_a_lookup_per_pass_gave(ict, monkeypatch):
    """The contact passes move the lips in y only, so who faces whom in (x, z) is looked up once a frame
    (`LipContact.near`: three k-d trees a frame were half of the frame); the result is the same to the bit."""
    _, _, d, _ = ict
    lips = d._lips
    assert lips.faces is not None, "the kit's lips are apart at rest: they meet over an area"
    seen = []
    resolve = type(lips).resolve
    monkeypatch.setattr(type(lips), "resolve", lambda self, pts, p0, passes=3: (seen.append(pts.copy()),
                                                                               resolve(self, pts, p0, passes)))
    resolved = d.deform(vec(raise_b_midlip=500, lower_t_midlip=250, raise_b_lip_lm=400, raise_b_lip_rm=400))
    pressed = seen[-1]
    assert lips.overlap(pressed).max() > 0.5, "the lips must press into each other for this to say anything"
    by_pass = pressed.copy()
    for _ in range(3):  # each pass with its own lookup, as before
        if lips.apply(by_pass, d.points0) <= 0.02:
            break
    lips.resolve(pressed, d.points0)
    assert np.array_equal(pressed, by_pass)
    assert np.allclose(resolved[lips.lo_rim], pressed[lips.lo_rim])


def test_a_raised_corner_carries_the_cheek_without_a_crease(ict):
    """Raised 600, a corner creased the ICT head's cheek 24 mm above it (150°), where the mouth's ring ended; it
    now carries the skin out to `deform.CORNER_REACH`."""
    from tests.test_mouth import cheek_crease

    face, rig, d, _ = ict
    assert cheek_crease(face, rig, d.deform(vec(raise_l_cornerlip=600))) < 35.0


def test_a_raised_corner_carries_the_cheek_further_out_than_up_or_in(ict):
    """The corner's reach is `deform.CORNER_REACH_OUT` straight out and `CORNER_REACH` up, down and towards the
    midline (`model.corner_reach_towards`): 0.5–0.6 MW0 out from the corner the ICT head's cheek comes up 0.4 of
    the corner's rise (0.23 with the one reach all round; the scanned smile lifts it 0.4 still 0.7 MW0 out), as
    far up 0.09, towards the midline not at all."""
    face, rig, d, _ = ict
    disp = d.deform(vec(raise_l_cornerlip=300, raise_l_cornerlip_o=300)) - d.points0
    c = d.points0[rig.feature_points["8.3"]]
    rise = disp[rig.feature_points["8.3"], 1]
    o = d.points0 - c
    dist, across = np.linalg.norm(o, axis=1), np.hypot(o[:, 0], o[:, 1])
    mw0 = 1024 * float(rig.fapu.MW)
    ring = d.mask("skin") & (dist > 0.5 * mw0) & (dist < 0.6 * mw0) & (o[:, 2] > -40)
    out = ring & (np.sign(c[0]) * o[:, 0] > 0.8 * across)
    up, inward = ring & (o[:, 1] > 0.8 * across), ring & (-np.sign(c[0]) * o[:, 0] > 0.8 * across)
    assert out.sum() > 4 and up.sum() > 20 and inward.sum() > 20
    assert disp[out, 1].mean() > 0.3 * rise
    assert disp[up, 1].mean() < 0.5 * disp[out, 1].mean()
    assert np.abs(disp[inward]).max() < 1e-9


def test_a_jaw_that_opens_and_goes_back_bends_the_skin_under_it_smoothly(ict):
    """open_jaw 900 with thrust_jaw −600 creased the ICT head where its jaw meets the neck (92°, a step seen from
    the side); `jaw.JAW_BAND_IN` spreads it (25°)."""
    from tests.test_mouth import under_jaw_crease

    face, rig, d, ck = ict
    pts = d.deform(vec(open_jaw=900, thrust_jaw=-600))
    assert ck.defects(pts).flipped == 0
    assert under_jaw_crease(face, rig, pts) < 40.0


def test_the_chin_swings_back_as_far_open_as_the_scan_without_a_fold(ict):
    """ICT-FaceKit's jawOpen takes the chin 28 mm down and 29 mm back. The jaw's turn now keeps part of its back
    motion (`jaw.GLIDE_SHARE`), and its bands are wider (`jaw.JAW_BAND_IN`, `JAW_BAND_OUT`): with the bands at one
    radius, open_jaw 1400 with thrust_jaw −400 (the chin about 28 mm down) folded two triangles under the jaw."""
    face, rig, d, ck = ict
    v21 = rig.feature_points["2.1"]
    moved = d.deform(vec(open_jaw=600))[v21] - face.points[v21]
    assert 0.25 < -moved[2] / -moved[1] < 0.5
    pts = d.deform(vec(open_jaw=1400, thrust_jaw=-400))
    assert ck.defects(pts).flipped == 0
    assert rig.fold_free[fap("open_jaw").number][1] >= 1900


def test_the_raised_chin_bends_the_skin_under_the_lower_lip_smoothly(ict):
    """The chin's muscle moves the lower lip half as far as the skin below it (`attenuate` lower_lip 0.5). As a
    step at the lip's edge that creased the skin there, 59° at depress_chin 341 (the ICT head's jawOpen fit sends
    it); eased across the edge (`Deformer._attenuation`), 29°."""
    from tests.test_mouth import sharpest_crease

    face, rig, d, _ = ict
    p = face.points
    c = p[rig.feature_points["2.3"]]
    keep = np.zeros(len(p), dtype=bool)
    keep[rig.groups["skin"]] = True
    keep &= (np.abs(p[:, 0]) < 8) & (p[:, 1] < c[1]) & (p[:, 1] > c[1] - 15) & (p[:, 2] > c[2] - 10)
    assert sharpest_crease(face, d.deform(vec(depress_chin=341)), keep) < 40.0
