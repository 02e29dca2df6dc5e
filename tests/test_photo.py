"""Photo faces: the wireframe, the muscle model on it, and the guards a flat picture needs (no rendering here)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from codec.faps import FAPS, fap
from muscles.photo.face import PhotoFaceError, load_photo_face
from muscles.photo.mesh import signed_areas
from muscles.photo.scene import (
    PhotoClampWarning,
    PhotoDeformer,
    PhotoScene,
    photo_face_mesh,
    photo_rig,
    pose_vector,
    to_image,
)
from muscles.resolve import INNER_OUTER, couple_lips

DEMO = Path(__file__).resolve().parents[1] / "assets" / "photo" / "astronaut.json"


def noise_image(w: int = 512, h: int = 512, seed: int = 3) -> np.ndarray:
    """A smooth random texture: every neighbourhood is distinct, so content can be tracked."""
    rng = np.random.default_rng(seed)
    small = rng.integers(0, 256, size=(h // 8 + 2, w // 8 + 2, 3)).astype(np.float64)
    big = np.kron(small, np.ones((8, 8, 1)))[:h, :w]
    k = np.ones(5) / 5
    for axis in (0, 1):
        big = np.apply_along_axis(lambda m: np.convolve(m, k, mode="same"), axis, big)
    return np.clip(big, 0, 255).astype(np.uint8)


@pytest.fixture(scope="module")
def scene() -> PhotoScene:
    """The demo's feature points on a synthetic picture (no scikit-image needed)."""
    photo = load_photo_face(DEMO)
    photo.set_image(noise_image())
    fm = photo_face_mesh(photo)
    rig = photo_rig(fm)
    return PhotoScene(photo, fm, rig, PhotoDeformer(fm, rig))


def translation_faps(scene: PhotoScene) -> list:
    """FAPs that move a feature point in the picture's plane and that the photo rig supports."""
    return [f for f in FAPS[2:] if f.number in scene.deformer.supported_faps and np.any(f.direction[:2])]


def test_wireframe_is_a_valid_ccw_triangulation(scene):
    pm = scene.face.photo_mesh
    np.testing.assert_allclose(scene.image_points(np.zeros(68)), pm.points)  # neutral = where they were put
    assert np.all(signed_areas(pm.points, pm.triangles) > 0)
    # every vertex is used, and the image corners are vertices (the border is anchored)
    assert len(np.unique(pm.triangles)) == pm.n_points
    w, h = pm.size
    for corner in ((-0.5, -0.5), (w - 0.5, -0.5), (-0.5, h - 0.5), (w - 0.5, h - 0.5)):
        assert np.min(np.linalg.norm(pm.points - corner, axis=1)) < 1e-9


def test_lip_seam_is_split_into_two_rims(scene):
    pm = scene.face.photo_mesh
    up, lo = pm.seam_upper[1:-1], pm.seam_lower[1:-1]
    assert len(up) > 10 and not set(up) & set(lo)
    np.testing.assert_allclose(pm.points[up], pm.points[lo])
    tri_sets = [set(t) for t in pm.triangles.tolist()]
    assert not any(s & set(up) and s & set(lo) for s in tri_sets), "a triangle joins the two lips"
    assert scene.face.feature_points["2.3"] in set(lo.tolist())


def test_most_translation_faps_are_supported(scene):
    supported = {f.number for f in translation_faps(scene)}
    for n in list(range(3, 14)) + [15, 18, 19, 20, 21, 22] + list(range(31, 43)) + list(range(51, 65)):
        assert n in supported, f"FAP {n}: {scene.deformer.unsupported_faps.get(n)}"


def test_each_fap_moves_its_feature_point_by_value_times_fapu(scene):
    unit = scene.rig.fapu.per_fap()
    checked = 0
    for f in translation_faps(scene):
        lo, hi = scene.deformer.safe_range(f.number)
        lo, hi = max(lo, f.min_value), min(hi, f.max_value)
        # half the safe range, in the direction that does not press one lip into the other
        for v in (int(0.5 * hi), int(0.5 * lo), int(0.2 * hi), int(0.2 * lo)):
            if v == 0:
                continue
            vec = np.zeros(68, dtype=np.int64)
            vec[f.number - 1] = v
            pts = to_image(scene.deformer.deform(vec))[: scene.deformer.n_photo]
            vid = scene.face.feature_points[f.feature_point]
            on_lower_rim = vid in set(scene.face.photo_mesh.seam_lower.tolist())
            lips_ok = scene.deformer.last_clamp.lips_met == 0 or not on_lower_rim
            if not scene.deformer.last_clamp.clamped and lips_ok:
                break
        else:
            pytest.fail(f"{f.name}: every test value clamps: {scene.deformer.last_clamp}")
        moved = pts[vid] - scene.face.photo_mesh.points[vid]
        expected = v * unit[f.number - 1] * np.array([f.direction[0], -f.direction[1]])  # image y points down
        assert np.abs(expected).max() > 1.0, f"{f.name}: test value {v} too small to see"
        np.testing.assert_allclose(moved, expected, atol=1e-3 * np.abs(expected).max(), err_msg=f.name)
        checked += 1
    assert checked >= 40


def test_image_border_never_moves(scene):
    border = scene.face.photo_mesh.border
    rng = np.random.default_rng(0)
    faps = translation_faps(scene)
    for _ in range(20):
        vec = np.zeros(68, dtype=np.int64)
        for f in rng.choice(faps, size=8, replace=False):
            vec[f.number - 1] = rng.integers(f.min_value, f.max_value + 1)
        pts = scene.deformer.deform(vec)[: scene.deformer.n_photo]
        assert np.array_equal(pts[border], scene.deformer.points0[border])
    # and the far background (beyond every muscle's reach) stays exactly where it was
    far = np.linalg.norm(scene.face.photo_mesh.points - [224, 130], axis=1) > 150
    assert np.array_equal(pts[far], scene.deformer.points0[: scene.deformer.n_photo][far])


@pytest.mark.parametrize("group", [2, 4, 8])
def test_no_triangle_flips_across_mouth_and_brow_slider_ranges(scene, group):
    d = scene.deformer
    pm = scene.face.photo_mesh
    a0 = signed_areas(pm.points, pm.triangles)
    clamped_any = False
    for f in FAPS:
        if f.group != group or f.number not in d.supported_faps:
            continue
        for v in np.linspace(f.min_value, f.max_value, 13).round().astype(int):
            vec = np.zeros(68, dtype=np.int64)
            vec[f.number - 1] = v
            pts = to_image(d.deform(vec))[: d.n_photo]
            areas = signed_areas(pts, pm.triangles)
            assert np.all(areas > 0), f"{f.name} = {v}: {np.sum(areas <= 0)} triangles flipped"
            raw = to_image(d.points0 + d.displacement(couple_lips(vec.astype(float))))[: d.n_photo]
            folds = np.any(signed_areas(raw, pm.triangles) < 0.02 * a0)
            if folds:  # the model only ever clamps when it says so ...
                assert d.last_clamp.clamped, f"{f.name} = {v} folds but the clamp says nothing"
                clamped_any = True
            if v and not folds and not d.last_clamp.clamped:  # ... and never when it need not
                assert np.allclose(pts, raw) or d.last_clamp.lips_met > 0
    assert clamped_any, "the standard limits are far beyond what a photo can show: some value must clamp"


def test_natural_ranges_do_not_clamp(scene):
    d = scene.deformer
    for name, v in [("raise_l_cornerlip", 600), ("raise_r_cornerlip_o", -600), ("raise_l_i_eyebrow", 150),
                    ("raise_r_i_eyebrow", -100), ("open_jaw", 800), ("stretch_l_cornerlip", 200)]:  # fmt: skip
        vec = np.zeros(68, dtype=np.int64)
        vec[fap(name).number - 1] = v
        d.deform(vec)
        assert not d.last_clamp.clamped, f"{name} = {v}: {d.last_clamp.message()}"


def test_clamp_warns_when_asked(scene):
    d = scene.deformer
    vec = np.zeros(68, dtype=np.int64)
    vec[fap("raise_l_i_eyebrow").number - 1] = 1800
    d.warn = True
    try:
        with pytest.warns(PhotoClampWarning, match="raise_l_i_eyebrow 1800"):
            d.deform(vec)
    finally:
        d.warn = False
    asked, used = d.last_clamp.faps[31]
    assert asked == 1800 and 0 < used < 1800


def test_lips_never_cross(scene):
    d = scene.deformer
    vec = np.zeros(68, dtype=np.int64)
    vec[fap("raise_b_midlip").number - 1] = 400  # the lower lip pushed up into the upper one
    pts = to_image(d.deform(vec))[: d.n_photo]
    pm = scene.face.photo_mesh
    gap = np.einsum("ij,ij->i", pts[pm.seam_lower] - pts[pm.seam_upper], pm.seam_normal)
    assert d.last_clamp.lips_met > 0
    assert np.all(gap >= -1e-9)


def test_jaw_opens_a_gap_between_the_lips_and_leaves_the_upper_face(scene):
    d = scene.deformer
    vec = np.zeros(68, dtype=np.int64)
    vec[2] = 800
    pts = to_image(d.deform(vec))[: d.n_photo]
    pm = scene.face.photo_mesh
    mid = len(pm.seam_upper) // 2
    assert pts[pm.seam_lower[mid], 1] - pts[pm.seam_upper[mid], 1] > 5.0
    upper_lip = scene.face.groups["upper_lip"]
    assert np.allclose(pts[upper_lip], pm.points[upper_lip])  # the upper lip stays with the skull
    above = pm.points[:, 1] < scene.photo.points["5.4"][1]  # and so does all above the cheekbones
    assert np.allclose(pts[above], pm.points[above])


def test_lip_twins_fill_in_only_zeros():
    v = np.zeros(68)
    v[11] = 300  # raise_l_cornerlip
    v[58] = 0
    v[5] = 10
    v[52] = -20  # both set: kept as they are
    out = couple_lips(v)
    assert out[58] == 300 and out[5] == 10 and out[52] == -20
    assert all(fap(a).unit == fap(b).unit for a, b in INNER_OUTER.items())


def test_groups_name_the_rules_regions(scene):
    g = scene.face.groups
    for name in ("upper_lip", "lower_lip", "jaw", "chin", "nose", "brow_l", "brow_r", "eyelid_upper_l"):
        assert name in g and len(g[name])
    assert not set(g["upper_lip"].tolist()) & set(g["lower_lip"].tolist())
    fp = scene.face.feature_points
    assert fp["8.1"] in g["upper_lip"] and fp["8.2"] in g["lower_lip"] and fp["2.1"] in g["jaw"]


def test_photo_poses_and_library_poses(scene):
    joy = pose_vector(scene, "joy")
    assert joy[fap("raise_l_cornerlip").number - 1] > 0 and joy[fap("raise_l_i_eyebrow").number - 1] > 0
    sad = pose_vector(scene, "sadness")
    assert sad[fap("raise_l_cornerlip").number - 1] < 0 and sad[fap("raise_l_i_eyebrow").number - 1] > 0
    try:  # not in the photo file: from the expression library (when its tables are installed)
        from muscles.resolve import default_library

        default_library()
    except Exception:  # noqa: BLE001 - any failure must surface as a PhotoFaceError naming the library
        with pytest.raises(PhotoFaceError, match="library"):
            pose_vector(scene, "surprise")
    else:
        surprise = pose_vector(scene, "surprise")
        assert surprise.shape == (68,) and np.any(surprise)
    with pytest.raises(Exception, match="nor an expression"):
        pose_vector(scene, "smirk")


def test_demo_file_is_valid_json_with_the_anchor_points():
    data = json.loads(DEMO.read_text())
    assert data["image"] == "skimage:astronaut"
    for k in ("3.5", "3.6", "9.3", "8.3", "8.4", "2.1"):
        assert k in data["points"]


@pytest.mark.parametrize("scale, jitter", [(1.0, 0.0), (0.6, 2.0), (1.4, 3.0)])
def test_a_face_fitted_from_the_anchors_alone_is_usable(scale, jitter):
    """The placement path without corrections (it once failed: an outer mouth corner on the lip seam)."""
    from muscles.photo.face import ANCHOR_IDS, from_json
    from muscles.photo.fit import fit_points

    doc = json.loads(DEMO.read_text())
    rng = np.random.default_rng(7)
    anchors = {k: (np.array(doc["points"][k]) - 256) * scale + 256 + rng.normal(0, jitter, 2) for k in ANCHOR_IDS}
    doc["points"] = fit_points(anchors, image_size=(512, 512))
    doc.pop("view")
    photo = from_json(doc)
    photo.set_image(noise_image())
    fm = photo_face_mesh(photo)
    d = PhotoDeformer(fm, photo_rig(fm))
    pm = fm.photo_mesh
    for n in list(range(3, 14)) + list(range(31, 39)) + list(range(51, 61)):
        assert n in d.supported_faps, f"FAP {n}: {d.unsupported_faps.get(n)}"
        f = fap(n)
        for v in (f.min_value, f.max_value // 3, f.max_value):
            vec = np.zeros(68, dtype=np.int64)
            vec[n - 1] = v
            pts = to_image(d.deform(vec))[: d.n_photo]
            assert np.all(signed_areas(pts, pm.triangles) > 0), f"{f.name} = {v}"


def test_a_closing_lid_slides_over_the_eye_and_an_opening_one_leaves_no_gap(scene):
    d = scene.deformer
    pm = scene.face.photo_mesh
    assert len(pm.lid_lines) == 4 and set(pm.eyeballs) == {"left", "right"}
    ball = scene.face.groups["eyeball_l"]
    irisd0 = scene.rig.fapu.IRISD * 1024
    close = min(1024, int(0.95 * d.safe_range(19)[1]))  # 1024: the upper lid down by the whole iris
    assert close >= 700, "a photo's upper lid should close most of the way without clamping"
    vec = np.zeros(68, dtype=np.int64)
    vec[fap("close_t_l_eyelid").number - 1] = close
    pts = to_image(d.deform(vec))[: d.n_photo]
    assert not d.last_clamp.clamped
    lid = scene.face.feature_points["3.1"]
    assert pts[lid, 1] - pm.points[lid, 1] == pytest.approx(irisd0 * close / 1024, rel=1e-3)
    assert np.allclose(pts[ball], pm.points[ball])  # the eye stays under the lid
    assert np.all(d.deform(vec)[ball, 2] < 0)  # and behind it
    vec[:] = 0
    vec[fap("close_t_l_eyelid").number - 1] = -300  # wider open
    pts = to_image(d.deform(vec))[: d.n_photo]
    for lid_ids, ball_ids, _ in pm.lid_lines:
        if lid_ids[len(lid_ids) // 2] in scene.face.groups["eyelid_upper_l"]:
            assert np.allclose(pts[ball_ids], pts[lid_ids])  # the eye's edge went with the lid: no gap
