"""The default face: what the rig, the deformer and the editor rely on (docs/face.md).

The committed assets/faces/default/face.npz is checked; one fresh generation per session checks that the
generator is deterministic and that the committed file is its current output.
"""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from codec.fapu import Fapu
from codec.fdp import FEATURE_POINT_IDS
from muscles.faces.generator.layout import L
from muscles.faces.generator.parts import signed_volume
from muscles.faces.mesh import (
    DEFAULT_FACE_PATH,
    REQUIRED_GROUPS,
    FaceFileError,
    FaceMesh,
    _npz_bytes,
    face_to_arrays,
    load_face,
    save_face,
)

#: FDP points on the face's left (+x) and their right-hand twins.
LEFT_RIGHT = [
    ("2.4", "2.5"), ("2.6", "2.7"), ("2.8", "2.9"), ("2.11", "2.12"), ("2.13", "2.14"),
    ("3.1", "3.2"), ("3.3", "3.4"), ("3.5", "3.6"), ("3.7", "3.12"), ("3.9", "3.10"), ("3.11", "3.8"),
    ("3.13", "3.14"), ("4.1", "4.2"), ("4.3", "4.4"), ("4.5", "4.6"), ("5.1", "5.2"), ("5.3", "5.4"),
    ("6.3", "6.4"), ("8.3", "8.4"), ("8.5", "8.6"), ("8.7", "8.8"), ("8.10", "8.9"), ("9.1", "9.2"),
    ("9.5", "9.4"), ("9.7", "9.6"), ("9.13", "9.14"), ("10.1", "10.2"), ("10.3", "10.4"), ("10.5", "10.6"),
    ("10.7", "10.8"), ("10.9", "10.10"), ("11.3", "11.2"),
]  # fmt: skip


@pytest.fixture(scope="module")
def face() -> FaceMesh:
    return load_face()


@pytest.fixture(scope="session")
def generated() -> FaceMesh:
    from muscles.faces.generator.build import build_face

    return build_face()


def _components(face: FaceMesh) -> np.ndarray:
    t = face.triangles
    e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    n = face.n_vertices
    A = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    return connected_components(A, directed=False)[1]


def _vertex_normals(face: FaceMesh) -> np.ndarray:
    p, t = face.points, face.triangles
    fn = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    vn = np.zeros_like(p)
    for k in range(3):
        np.add.at(vn, t[:, k], fn)
    return vn / np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-12)


def test_size_and_arrays(face):
    assert 5000 <= face.n_vertices <= 30000
    assert face.points.dtype == np.float64 and face.points.shape == (face.n_vertices, 3)
    assert face.triangles.dtype == np.int64 and face.triangles.shape[1] == 3
    assert face.colors.dtype == np.uint8 and face.colors.shape == (face.n_vertices, 3)
    # every vertex is used by some triangle (no stray points for the deformer to carry)
    assert np.array_equal(np.unique(face.triangles), np.arange(face.n_vertices))


def test_head_proportions(face):
    """Head 215-235 mm tall (vertex to menton), 140-165 mm wide, 180-205 mm long (FACE.md)."""
    skin = face.points[face.groups["skin"]]
    height = face.fp_position("11.4")[1] - face.fp_position("2.1")[1]
    assert 215 <= height <= 235
    head = skin[skin[:, 1] > face.fp_position("3.5")[1] + 10]
    assert 140 <= np.ptp(head[:, 0]) <= 165
    assert 180 <= np.ptp(head[:, 2]) <= 205


def test_all_feature_points_accounted_for(face):
    placed = set(face.feature_points) | set(face.virtual_points)
    for fp in FEATURE_POINT_IDS:
        assert fp in placed or fp in face.missing, fp
    assert all(isinstance(w, str) and len(w) > 10 for w in face.missing.values())
    assert len(face.missing) <= 2
    assert set(face.fp_positions()) == placed
    assert "7.1" in face.virtual_points  # the top of the spine is inside the head


def test_virtual_spine_point_is_inside_the_head(face):
    p = face.fp_position("7.1")
    ear_l, ear_r = face.fp_position("10.1"), face.fp_position("10.2")
    assert ear_r[0] < p[0] < ear_l[0]
    assert face.fp_position("2.1")[1] < p[1] < face.fp_position("3.5")[1]
    assert face.fp_position("11.6")[2] < p[2] < face.fp_position("9.3")[2]


def test_fapu_in_adult_ranges(face):
    f = Fapu.from_feature_points(face.fp_positions())
    d0 = {k: getattr(f, k) * 1024 for k in ("ES", "ENS", "MNS", "MW", "IRISD")}
    assert 58 <= d0["ES"] <= 66
    assert 40 <= d0["ENS"] <= 55
    assert 24 <= d0["MNS"] <= 33
    assert 48 <= d0["MW"] <= 58
    assert d0["IRISD"] == pytest.approx(2 * L.iris_radius, rel=0.02)
    assert f.AU == 1e-5


def test_lids_tangent_to_iris(face):
    for up, lo, pupil in (("3.1", "3.3", "3.5"), ("3.2", "3.4", "3.6")):
        c = face.fp_position(pupil)
        assert face.fp_position(up)[1] - c[1] == pytest.approx(L.iris_radius, abs=0.15)
        assert c[1] - face.fp_position(lo)[1] == pytest.approx(L.iris_radius, abs=0.15)
        assert abs(face.fp_position(up)[0] - c[0]) < 1.5


def test_lips_are_separate_along_the_mouth_line(face):
    up, lo = set(face.groups["upper_lip"].tolist()), set(face.groups["lower_lip"].tolist())
    assert up and lo and not (up & lo)
    t = face.triangles
    in_up = np.isin(t, list(up)).any(axis=1)
    in_lo = np.isin(t, list(lo)).any(axis=1)
    assert not np.any(in_up & in_lo), "a triangle joins the upper lip to the lower lip"
    # closed mouth: the inner lip points coincide but are different vertices on different lips
    a, b = face.feature_points["2.2"], face.feature_points["2.3"]
    assert a != b and a in up and b in lo
    assert np.linalg.norm(face.points[a] - face.points[b]) < 1e-9


def test_eyeballs_are_separate_components(face):
    comp = _components(face)
    for side in ("l", "r"):
        ids = face.groups[f"eyeball_{side}"]
        labels = np.unique(comp[ids])
        assert len(labels) == 1
        assert np.array_equal(np.flatnonzero(comp == labels[0]), ids)
        assert set(face.groups[f"pupil_{side}"]) <= set(face.groups[f"iris_{side}"]) <= set(ids)
    assert comp[face.groups["eyeball_l"][0]] != comp[face.groups["eyeball_r"][0]]


def test_pupil_is_a_third_of_the_iris(face):
    for side, fp in (("l", "3.5"), ("r", "3.6")):
        c = face.fp_position(fp)
        r_pupil = np.hypot(*(face.points[face.groups[f"pupil_{side}"]] - c)[:, :2].T).max()
        r_iris = np.hypot(*(face.points[face.groups[f"iris_{side}"]] - c)[:, :2].T).max()
        assert r_iris == pytest.approx(L.iris_radius, rel=0.02)
        assert r_pupil / r_iris == pytest.approx(1 / 3, rel=0.03)


def test_eyelids_lie_just_outside_the_eyeballs(face):
    for side in ("l", "r"):
        centre = face.pivots[f"eye_{side}"]
        ball = face.points[face.groups[f"eyeball_{side}"]]
        radius = np.linalg.norm(ball - centre, axis=1)
        assert np.allclose(radius, L.eyeball_radius)
        for lid in (f"eyelid_upper_{side}", f"eyelid_lower_{side}"):
            d = np.linalg.norm(face.points[face.groups[lid]] - centre, axis=1)
            assert d.min() > L.eyeball_radius and np.median(d) < L.eyeball_radius + 3.0


def test_triangles_consistently_oriented(face):
    t = face.triangles
    directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    keys = directed[:, 0] * face.n_vertices + directed[:, 1]
    assert len(np.unique(keys)) == len(keys), "an edge is traversed twice in the same direction"
    assert not np.any((t[:, 0] == t[:, 1]) | (t[:, 1] == t[:, 2]) | (t[:, 0] == t[:, 2]))


def test_normals_point_outwards(face):
    comp = _components(face)
    for g in ("eyeball_l", "eyeball_r", "teeth_upper", "teeth_lower", "tongue", "ear_l", "ear_r"):
        ids = face.groups[g]
        tris = face.triangles[np.isin(face.triangles[:, 0], ids)]
        assert np.all(comp[tris] == comp[ids[0]])
        assert signed_volume(face.points, tris) > 0, g
    n = _vertex_normals(face)
    expect = {"9.3": (0, 0, 1), "11.4": (0, 1, 0), "11.6": (0, 0, -1), "2.10": (0, 0, 1), "5.1": (1, 0, 0.5),
              "5.2": (-1, 0, 0.5), "2.1": (0, -1, 0.3)}  # fmt: skip
    for fp, d in expect.items():
        d = np.array(d, float) / np.linalg.norm(d)
        assert n[face.feature_points[fp]] @ d > 0.5, fp
    # the head's skin faces away from the head's centre, below the chin from a point 20 mm above on the
    # neck's axis (the neck's base widens towards the shoulders, so it faces up there; its cut faces down)
    # (ears and the lips' inner sleeves aside: their backs and inner surfaces rightly face the head or the mouth)
    skin = np.setdiff1d(face.groups["skin"], np.union1d(face.groups["ear_l"], face.groups["ear_r"]))
    skin = skin[np.linalg.norm(face.points[skin] - face.fp_position("2.2"), axis=1) > 12]
    # (and the lid strips' inner edges, where the eye sockets join them: their normals turn to the eye)
    inside = np.concatenate([face.groups[g] for g in ("eye_socket_l", "eye_socket_r", "mouth_interior")])
    seam = np.unique(face.triangles[np.isin(face.triangles, inside).any(axis=1)])
    skin = np.setdiff1d(skin, seam)
    centre = np.zeros((len(skin), 3))
    below = face.points[skin, 1] < face.fp_position("2.1")[1]
    centre[below, 1] = face.points[skin[below], 1] + 20.0
    facing = np.einsum("ij,ij->i", n[skin], face.points[skin] - centre) > 0
    assert facing.mean() > 0.995


def test_feature_points_on_their_side(face):
    for left, right in LEFT_RIGHT:
        pl, pr = face.fp_position(left), face.fp_position(right)
        assert pl[0] > 0 > pr[0], (left, right)
        assert np.allclose(pl * [-1, 1, 1], pr, atol=0.6), (left, right)
    for mid in ("2.1", "2.2", "2.3", "2.10", "8.1", "8.2", "9.3", "9.12", "9.15", "11.1", "11.4", "11.6"):
        assert abs(face.fp_position(mid)[0]) < 0.5, mid


def test_feature_points_lie_in_their_groups(face):
    g = {k: set(v.tolist()) for k, v in face.groups.items()}
    fp = face.feature_points
    assert fp["2.2"] in g["upper_lip"] and fp["2.3"] in g["lower_lip"]
    assert {fp["2.3"], fp["2.1"], fp["2.10"], fp["8.2"]} <= g["jaw"]
    assert fp["2.10"] in g["chin"] and fp["2.1"] in g["jaw"]
    assert fp["3.1"] in g["eyelid_upper_l"] and fp["3.3"] in g["eyelid_lower_l"]
    assert fp["3.2"] in g["eyelid_upper_r"] and fp["3.4"] in g["eyelid_lower_r"]
    assert fp["3.5"] in g["pupil_l"] and fp["3.6"] in g["pupil_r"]
    assert {fp["4.1"], fp["4.3"], fp["4.5"]} <= g["brow_l"] and {fp["4.2"], fp["4.4"], fp["4.6"]} <= g["brow_r"]
    assert {fp["9.3"], fp["9.1"], fp["9.2"]} <= g["nose"]
    assert {fp["10.1"], fp["10.3"], fp["10.5"]} <= g["ear_l"]
    assert {fp["9.8"], fp["9.10"]} <= g["teeth_upper"] and {fp["9.9"], fp["9.11"]} <= g["teeth_lower"]
    assert {fp["6.1"], fp["6.2"], fp["6.3"], fp["6.4"]} <= g["tongue"]


def test_groups(face):
    for name in REQUIRED_GROUPS:
        ids = face.groups[name]
        assert len(ids) > 0, name
        assert np.all(np.diff(ids) > 0), name
    g = {k: set(v.tolist()) for k, v in face.groups.items()}
    assert g["lower_lip"] <= g["jaw"] and g["chin"] <= g["jaw"] and g["teeth_lower"] <= g["jaw"]
    assert not (g["jaw"] & (g["upper_lip"] | g["nose"] | g["teeth_upper"] | g["eyelid_upper_l"]))
    assert not (g["brow_l"] & (g["eyelid_upper_l"] | g["eyelid_lower_l"]))
    for name, ids in face.groups.items():
        x = face.points[ids, 0]
        if name.endswith("_l"):
            assert np.all(x > 0), name
        elif name.endswith("_r"):
            assert np.all(x < 0), name
    # the jaw stays in front of the ears and below the mouth line
    jaw = face.points[face.groups["jaw"]]
    assert jaw[:, 1].max() < face.fp_position("10.1")[1]
    assert jaw[:, 2].min() > face.fp_position("10.3")[2]
    assert np.allclose(face.pivots["jaw"][0], 0.0) and face.pivots["jaw"][2] < face.fp_position("2.1")[2]


def test_mouth_parts_sit_behind_the_lips(face):
    lip_front = face.fp_position("2.2")[2]
    for g in ("teeth_upper", "teeth_lower", "tongue", "mouth_interior"):
        assert face.points[face.groups[g], 2].max() < lip_front, g
    # neutral: teeth touching, tongue tip at the boundary between upper and lower teeth
    assert face.fp_position("9.10")[1] == pytest.approx(face.fp_position("9.11")[1], abs=0.3)
    tip = face.fp_position("6.1")
    assert abs(tip[1] - face.fp_position("9.10")[1]) < 2.0
    assert tip[2] < face.fp_position("9.10")[2]
    dark = face.colors[face.groups["mouth_interior"]].astype(int).sum(axis=1)
    assert np.median(dark) < 200  # a dark interior, not skin


def test_colours_distinguish_the_parts(face):
    def mean(g):
        return face.colors[face.groups[g]].astype(float).mean(axis=0)

    assert mean("pupil_l").sum() < 100
    assert mean("iris_l")[2] > mean("iris_l")[0]  # blue-ish iris
    skin, lips = face.colors[face.feature_points["5.1"]].astype(float), face.colors[face.feature_points["2.3"]]
    assert lips[1] < skin[1] - 30  # lips redder than the cheek
    assert face.colors[face.feature_points["4.3"]].astype(float).sum() < skin.sum() - 150  # brows dark


def test_polydata(face):
    mesh = face.to_polydata()
    assert mesh.n_points == face.n_vertices and mesh.n_cells == len(face.triangles)
    assert np.array_equal(mesh.point_data["rgb"], face.colors)


def test_save_load_round_trip_and_bytes_are_stable(face, tmp_path):
    p1, p2 = tmp_path / "a.npz", tmp_path / "b.npz"
    save_face(face, p1)
    save_face(load_face(p1), p2)
    assert p1.read_bytes() == p2.read_bytes()
    back = load_face(p2)
    assert np.array_equal(back.points, face.points) and back.feature_points == face.feature_points
    assert all(np.array_equal(back.groups[k], v) for k, v in face.groups.items())
    assert all(np.array_equal(back.pivots[k], v) for k, v in face.pivots.items())


def test_load_errors_name_file_and_field(face, tmp_path):
    with pytest.raises(FaceFileError, match="no such face file"):
        load_face(tmp_path / "nope.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip")
    with pytest.raises(FaceFileError, match="junk.npz"):
        load_face(junk)
    arrays = face_to_arrays(face)
    for drop, pattern in (("points", "field 'points'"), ("group__jaw", "required groups missing: jaw")):
        broken = {k: v for k, v in arrays.items() if k != drop}
        path = tmp_path / f"no_{drop}.npz"
        path.write_bytes(_npz_bytes(broken))
        with pytest.raises(FaceFileError, match=pattern):
            load_face(path)
    future = dict(arrays, format_version=np.array(99))
    (tmp_path / "v99.npz").write_bytes(_npz_bytes(future))
    with pytest.raises(FaceFileError, match="unsupported version 99"):
        load_face(tmp_path / "v99.npz")
    bad = dict(arrays, fp_vertices=arrays["fp_vertices"] + face.n_vertices)
    (tmp_path / "bad.npz").write_bytes(_npz_bytes(bad))
    with pytest.raises(FaceFileError, match="feature point 2.1 -> vertex"):
        load_face(tmp_path / "bad.npz")


def test_npz_has_no_pickles_and_fixed_timestamps():
    with zipfile.ZipFile(io.BytesIO(DEFAULT_FACE_PATH.read_bytes())) as zf:
        assert all(i.date_time == (1980, 1, 1, 0, 0, 0) for i in zf.infolist())
        names = [i.filename for i in zf.infolist()]
    assert names == sorted(names)
    with np.load(DEFAULT_FACE_PATH, allow_pickle=False) as z:
        assert all(z[k].dtype != object for k in z.files)


#: Coordinates may differ in the last bits between CPUs (numpy takes other SIMD paths on AVX-512: 1.4e-14 mm
#: seen); a real change of the generator moves points by far more than this (mm).
GENERATOR_ATOL_MM = 1e-9


def face_differences(a: dict, b: dict, atol: float = GENERATOR_ATOL_MM) -> list[str]:
    """What differs between two faces' arrays: floats within ``atol``, 8-bit colours within one level when
    ``atol`` > 0 (they are rounded from floats), every other array exactly."""
    out = [f"keys differ: {sorted(set(a) ^ set(b))}"] if a.keys() != b.keys() else []
    for k in sorted(set(a) & set(b)):
        x, y = np.asarray(a[k]), np.asarray(b[k])
        if x.shape != y.shape or x.dtype.kind != y.dtype.kind:
            out.append(f"{k}: shape/kind {x.shape}/{x.dtype} vs {y.shape}/{y.dtype}")
        elif x.dtype.kind == "f":
            if not np.allclose(x, y, rtol=0.0, atol=atol):
                out.append(f"{k}: up to {np.abs(x - y).max():.3g} apart")
        elif x.dtype == np.uint8 and atol > 0:
            if np.abs(x.astype(int) - y.astype(int)).max(initial=0) > 1:
                out.append(f"{k}: colours differ by more than one level")
        elif not np.array_equal(x, y):
            out.append(f"{k}: values differ")
    return out


def test_generator_is_deterministic_and_matches_the_committed_face(face, generated, tmp_path):
    diffs = face_differences(face_to_arrays(face), face_to_arrays(generated))
    assert not diffs, "regenerate with python -m muscles.faces.generator: " + "; ".join(diffs)
    save_face(generated, tmp_path / "g.npz")
    again = face_to_arrays(load_face(tmp_path / "g.npz"))
    assert not face_differences(face_to_arrays(generated), again, atol=0.0)  # the file keeps every bit


def test_face_comparison_tolerates_float_noise_but_not_a_change(face):
    a = face_to_arrays(face)
    noisy = {k: (v + 1.4e-14 if np.asarray(v).dtype.kind == "f" else v) for k, v in a.items()}
    assert face_differences(a, noisy) == []
    moved = dict(a, points=np.asarray(a["points"]) + np.where(np.arange(len(a["points"]))[:, None] == 7, 1e-6, 0.0))
    assert face_differences(a, moved) == ["points: up to 1e-06 apart"]
    retopo = dict(a, triangles=np.asarray(a["triangles"])[::-1])
    assert face_differences(a, retopo) == ["triangles: values differ"]
    repaint = dict(a, colors=np.asarray(a["colors"]) // 2)
    assert face_differences(a, repaint) == ["colors: colours differ by more than one level"]


def test_opening_the_jaw_opens_the_mouth(face):
    """Rotating the jaw group about the hinge parts the lips: no triangle joins the jaw to the upper lip,
    so nothing is torn or stretched across the mouth line."""
    jaw = face.groups["jaw"]
    t = face.triangles
    assert not np.any(np.isin(t, jaw).any(axis=1) & np.isin(t, face.groups["upper_lip"]).any(axis=1))
    a = np.radians(10)
    rot = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    pts = face.points.copy()
    pts[jaw] = (pts[jaw] - face.pivots["jaw"]) @ rot.T + face.pivots["jaw"]
    top, bottom = pts[face.feature_points["2.2"]], pts[face.feature_points["2.3"]]
    assert np.array_equal(top, face.points[face.feature_points["2.2"]])
    assert top[1] - bottom[1] > 10.0
    # the opening shows the dark interior: it lies behind the gap, across its width
    inner = face.points[face.groups["mouth_interior"]]
    gap_x = abs(face.fp_position("2.4")[0])
    assert inner[:, 0].min() < -0.6 * gap_x and inner[:, 0].max() > 0.6 * gap_x
    assert inner[:, 1].min() < bottom[1] and inner[:, 1].max() > top[1]


def test_generator_command_writes_the_face(face, tmp_path, monkeypatch, capsys):
    import muscles.faces.generator.build as fg

    monkeypatch.setattr(fg, "build_face", lambda: face)  # the generation itself is checked above
    out = tmp_path / "sub" / "face.npz"
    assert fg.main([str(out)]) == 0
    assert out.read_bytes() == DEFAULT_FACE_PATH.read_bytes()
    assert f"{face.n_vertices} vertices" in capsys.readouterr().out


@pytest.mark.gui
def test_renders_show_a_skin_coloured_head(face, tmp_path):
    import imageio.v3 as iio

    from muscles.faces.generator.render import VIEWS, render_views

    paths = render_views(face, tmp_path, size=(240, 260))
    assert [p.name for p in paths] == [f"face_{v}.png" for v in VIEWS]
    for p in paths:
        img = iio.imread(p)[..., :3].astype(int)
        background = img[0, 0]
        covered = np.abs(img - background).sum(axis=2) > 30
        assert 0.15 < covered.mean() < 0.8, p.name  # a head fills the frame, not a speck or a blob
        h, w = covered.shape
        assert covered[h // 3 : 2 * h // 3, w // 3 : 2 * w // 3].mean() > 0.9, p.name  # centred
        face_px = img[covered]
        assert np.median(face_px[:, 0]) > np.median(face_px[:, 2]) + 20, p.name  # warm skin, not grey
