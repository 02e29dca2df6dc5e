"""Importing a user mesh: a subdivided, differently proportioned copy of the default face, written to OBJ,
animates with its own FAPU; feature points snap with the distance reported; bad input names what is wrong."""

from __future__ import annotations

import numpy as np
import pytest

from codec.faps import fap
from codec.fapu import Fapu
from muscles.deform import Deformer
from muscles.faces.featurefile import FeaturePoints, parse_text
from muscles.faces.importer import MeshImportError, import_face, read_mesh
from muscles.faces.mesh import load_face
from muscles.rig_build import build_rig
from tests.test_deform import planar

#: FAPs whose feature point the rig moves by exactly value x FAPU x direction on the default face.
TRANSLATION_FAPS = (
    "open_jaw", "thrust_jaw", "shift_jaw", "stretch_l_cornerlip", "stretch_r_cornerlip", "raise_l_cornerlip",
    "raise_r_cornerlip", "lower_t_midlip", "raise_b_midlip", "lower_t_lip_lm", "lower_t_lip_rm", "raise_b_lip_lm",
    "raise_b_lip_rm",
    "push_b_lip", "push_t_lip", "depress_chin", "thrust_l_eyeball", "thrust_r_eyeball",
    "raise_l_i_eyebrow", "raise_r_i_eyebrow", "raise_l_m_eyebrow", "raise_r_m_eyebrow", "raise_l_o_eyebrow",
    "raise_r_o_eyebrow", "squeeze_l_eyebrow", "squeeze_r_eyebrow", "puff_l_cheek", "puff_r_cheek",
    "lift_l_cheek", "lift_r_cheek", "lower_t_midlip_o", "raise_b_midlip_o", "stretch_l_cornerlip_o",
    "stretch_r_cornerlip_o", "lower_t_lip_lm_o", "lower_t_lip_rm_o", "raise_b_lip_lm_o", "raise_b_lip_rm_o",
    "raise_l_cornerlip_o", "raise_r_cornerlip_o", "stretch_l_nose", "stretch_r_nose", "raise_nose", "bend_nose",
    "raise_l_ear", "raise_r_ear", "pull_l_ear", "pull_r_ear",
)  # fmt: skip


def reshape(p: np.ndarray) -> np.ndarray:
    """Another head: 12% wider, 7% shorter with a bend (not an affine map), 5% deeper."""
    p = np.atleast_2d(np.asarray(p, dtype=float))
    return np.c_[1.12 * p[:, 0], 0.93 * p[:, 1] + 0.0006 * p[:, 0] ** 2, 1.05 * p[:, 2]]


@pytest.fixture(scope="module")
def face():
    return load_face()


@pytest.fixture(scope="module")
def template_rig(face):
    return build_rig(face)


@pytest.fixture(scope="module")
def user_mesh(face, tmp_path_factory):
    """The default face, subdivided once (4x the triangles), reshaped and written as OBJ."""
    mesh = face.to_polydata().subdivide(1, "linear")  # keeps the original vertices first, in order
    mesh.points = reshape(np.asarray(mesh.points))
    path = tmp_path_factory.mktemp("mesh") / "user_head.obj"
    mesh.save(path)
    return path, mesh


@pytest.fixture(scope="module")
def user_raw(user_mesh):
    """The OBJ read once (the error tests reuse it)."""
    return read_mesh(user_mesh[0])


@pytest.fixture(scope="module")
def small_mesh(face, tmp_path_factory):
    """The default face reshaped, not subdivided (for tests that need any other head, quickly)."""
    mesh = face.to_polydata()
    mesh.points = reshape(np.asarray(mesh.points))
    path = tmp_path_factory.mktemp("small") / "small_head.ply"
    mesh.save(path)
    return path


def feature_file(face) -> FeaturePoints:
    """Every third point by vertex id, the others by coordinates 0.05 mm off their vertex (to be snapped)."""
    lines = []
    for i, (fp, v) in enumerate(sorted(face.feature_points.items())):
        if i % 3 == 0:
            lines.append(f"{fp} vertex {v}")
        else:
            x, y, z = (float(c) for c in reshape(face.points[v])[0] + 0.05)
            lines.append(f"{fp} {x!r} {y!r} {z!r}")
    return parse_text("\n".join(lines) + "\n", "user_head.fp")


@pytest.fixture(scope="module")
def imported(face, user_raw):
    return import_face(user_raw, feature_file(face), template=face)


def test_imported_mesh_animates_with_its_own_fapu(face, template_rig, imported):
    user, report = imported
    rig = build_rig(user, template=template_rig)
    expected_fapu = Fapu.from_feature_points(user.fp_positions())
    assert rig.fapu == expected_fapu
    assert rig.fapu.ES == pytest.approx(1.12 * template_rig.fapu.ES, rel=0.01)  # wider head, wider FAPU
    assert rig.fapu.MNS == pytest.approx(0.93 * template_rig.fapu.MNS, rel=0.01)
    deformer = Deformer(user, rig)
    unit = rig.fapu.per_fap()
    for name in TRANSLATION_FAPS:
        f = fap(name)
        frame = np.zeros(68, dtype=np.int64)
        frame[f.index] = 200
        vid = user.feature_points[f.feature_point]
        moved = deformer.deform(frame)[vid] - user.points[vid]
        want = 200 * unit[f.index] * f.direction
        assert np.linalg.norm(planar(deformer, f, moved - want)) <= 0.02 * np.linalg.norm(want), name


def test_feature_points_are_snapped_with_the_distance_reported(face, imported):
    user, report = imported
    assert len(report.given_vertices) == len(range(0, len(face.feature_points), 3))
    assert report.snapped and all(d == pytest.approx(0.05 * np.sqrt(3), abs=1e-3) for _, d in report.snapped.values())
    assert any("snapped to their nearest vertex" in line and "0.087 away" in line for line in report.lines())
    # a snapped point lands on the subdivided mesh's copy of the default face's vertex (or one at the same place)
    for fp, (v, _) in report.snapped.items():
        np.testing.assert_allclose(user.points[v], reshape(face.points[face.feature_points[fp]])[0], atol=1e-4)


def test_unmarked_feature_points_are_estimated_from_the_default_face(face, small_mesh):
    marked = ("3.1", "3.3", "3.5", "3.6", "8.3", "8.4", "9.15", "2.2", "2.1", "11.4", "10.1", "10.2", "9.3", "11.6")
    fps = FeaturePoints(path="few.txt", vertices={k: face.feature_points[k] for k in marked})
    user, report = import_face(small_mesh, fps, template=face)
    assert set(report.given_vertices) == set(marked)
    estimated = [k for k, (v, _) in report.estimated.items() if v is not None]
    assert len(estimated) >= 60
    truth = {k: reshape(face.fp_position(k))[0] for k in estimated}
    err = {k: float(np.linalg.norm(user.fp_position(k) - truth[k])) for k in estimated}
    assert np.median(list(err.values())) < 0.1  # mm: the reshaped head is not an affine copy, yet close
    assert max(err.values()) < 2.0, max(err.items(), key=lambda kv: kv[1])


def test_points_with_no_geometry_stay_where_given(face, small_mesh):
    coords = {k: reshape(face.fp_position(k))[0] for k in face.feature_points}
    spine = reshape(face.fp_position("7.1"))[0] + [0.0, 1.0, 0.0]
    coords["7.1"] = spine  # the top of the spine is inside the head: far from any vertex, and that is right
    user, report = import_face(small_mesh, FeaturePoints.from_coords(coords), template=face)
    np.testing.assert_array_equal(user.virtual_points["7.1"], spine)
    assert "7.1" not in report.snapped and "7.1" not in report.estimated


def test_groups_come_from_the_feature_points_and_the_lips_are_split(face, imported):
    user, report = imported
    n0 = face.n_vertices
    for g in ("upper_lip", "lower_lip", "brow_l", "eyelid_upper_l", "eyeball_l", "pupil_r", "teeth_lower"):
        orig = user.groups[g][user.groups[g] < n0]  # the original vertices keep their groups
        assert set(orig.tolist()) == set(face.groups[g].tolist()), g
    assert not set(user.groups["upper_lip"].tolist()) & set(user.groups["lower_lip"].tolist())
    assert report.lips.startswith("lips: split along the mouth line")
    assert user.feature_points["2.2"] in set(user.groups["upper_lip"].tolist())
    assert user.feature_points["2.3"] in set(user.groups["lower_lip"].tolist())


def test_eyes_of_an_imported_mesh_turn(face, template_rig, imported):
    user, _ = imported
    rig = build_rig(user, template=template_rig)
    frame = np.zeros(68, dtype=np.int64)
    frame[fap("yaw_l_eyeball").index] = 20000  # 0.2 rad
    pts = Deformer(user, rig).deform(frame)
    pupil = user.groups["pupil_l"]
    assert np.linalg.norm(pts[pupil] - user.points[pupil], axis=1).min() > 1.0


def test_a_mesh_closed_along_the_mouth_line_is_reported(face, template_rig, tmp_path):
    closed = face.to_polydata()
    closed.points = reshape(np.asarray(closed.points))
    closed = closed.clean(tolerance=1e-9)  # merges the two lip rims into one surface
    path = tmp_path / "closed.ply"
    closed.save(path)
    fps = FeaturePoints.from_coords({k: reshape(face.fp_position(k))[0] for k in face.feature_points})
    user, report = import_face(path, fps, template=face)
    assert user.feature_points["2.2"] == user.feature_points["2.3"]
    assert "the mesh is closed there" in report.lips and "the lips cannot part" in report.lips
    rig = build_rig(user, template=template_rig)  # still a working rig: the lips move, they just cannot part
    frame = np.zeros(68, dtype=np.int64)
    frame[fap("raise_b_midlip_o").index] = 200
    vid = user.feature_points["8.2"]
    moved = Deformer(user, rig).deform(frame)[vid] - user.points[vid]
    assert moved[1] == pytest.approx(200 * rig.fapu.MNS, rel=0.02)


def test_a_mesh_without_eyeballs_or_mouth_parts_says_so_and_still_rigs(face, template_rig, tmp_path):
    import pyvista as pv

    inner = np.concatenate([face.groups[g] for g in ("eyeball_l", "eyeball_r", "iris_l", "iris_r", "pupil_l",
                                                      "pupil_r", "teeth_upper", "teeth_lower", "tongue")])
    keep = np.ones(face.n_vertices, bool)
    keep[inner] = False
    new_id = np.cumsum(keep) - 1
    tris = face.triangles[keep[face.triangles].all(axis=1)]
    pts = reshape(face.points[keep])
    path = tmp_path / "shell.vtk"
    pv.PolyData(pts, np.c_[np.full(len(tris), 3), new_id[tris]].ravel()).save(path)
    coords = {k: reshape(face.fp_position(k))[0] for k, v in face.feature_points.items() if keep[v]}
    coords["3.5"] = reshape(face.fp_position("3.1"))[0] * [1, 0, 1] + [0, reshape(face.fp_position("3.5"))[0][1], 0]
    coords["3.6"] = reshape(face.fp_position("3.2"))[0] * [1, 0, 1] + [0, reshape(face.fp_position("3.6"))[0][1], 0]
    user, report = import_face(path, FeaturePoints.from_coords(coords), template=face)
    note = next(n for n in report.notes if n.startswith("no geometry for"))
    for g in ("eyeball_l", "pupil_r", "teeth_upper", "tongue"):
        assert g in note and len(user.groups[g]) == 0
    rig = build_rig(user, template=template_rig)
    assert not rig.eyes  # no rigid eyes to turn: the deformer reports FAPs 23-26 as unsupported
    frame = np.zeros(68, dtype=np.int64)
    frame[fap("raise_l_i_eyebrow").index] = 200
    vid = user.feature_points["4.1"]
    moved = Deformer(user, rig).deform(frame)[vid] - user.points[vid]
    assert moved[1] == pytest.approx(200 * rig.fapu.ENS, rel=0.02)


def test_lip_points_find_their_own_rims_on_a_decimated_mesh(face, tmp_path):
    """Regression: on a decimated head the nearest vertex to the shared spot of 2.2 and 2.3 was one rim's, so
    both points landed on it and the open mouth was reported closed."""
    mesh = face.to_polydata().triangulate().decimate(0.7)
    path = tmp_path / "decimated.ply"
    mesh.save(path)
    fps = FeaturePoints.from_coords({k: face.fp_position(k) for k in face.feature_points})
    user, report = import_face(path, fps, template=face)
    assert user.feature_points["2.2"] != user.feature_points["2.3"]
    assert user.feature_points["2.2"] in set(user.groups["upper_lip"].tolist())
    assert user.feature_points["2.3"] in set(user.groups["lower_lip"].tolist())
    assert report.lips.startswith("lips: split along the mouth line")


def test_a_coarse_mesh_still_rigs(face, template_rig, tmp_path):
    """Regression: on a decimated head a lip point snapped into the jaw group, and build_rig refused the rig
    ("group 'jaw' holds the muscle's own control point 2.2")."""
    coarse = face.to_polydata().triangulate().decimate(0.9)
    path = tmp_path / "coarse.ply"
    coarse.save(path)
    fps = FeaturePoints.from_coords({k: face.fp_position(k) for k in face.feature_points})
    user, report = import_face(path, fps, template=face, max_snap=10.0)
    assert user.n_vertices < face.n_vertices / 5
    rig = build_rig(user, template=template_rig)
    d = Deformer(user, rig)
    frame = np.zeros(68, dtype=np.int64)
    frame[fap("raise_l_i_eyebrow").index] = 200
    vid = user.feature_points["4.1"]
    assert (d.deform(frame)[vid] - user.points[vid])[1] == pytest.approx(200 * rig.fapu.ENS, rel=0.02)
    assert all(why for why in d.unsupported_faps.values())  # what it cannot show, it says why


@pytest.mark.parametrize("ext", ["ply", "vtk", "stl"])
def test_other_formats_read_the_same_geometry(user_mesh, tmp_path, ext):
    path = tmp_path / f"head.{ext}"
    user_mesh[1].save(path)
    raw = read_mesh(path)
    if ext == "stl":  # STL stores corners, not shared vertices: compare as point sets
        assert len(raw.triangles) == user_mesh[1].n_cells
    else:
        np.testing.assert_allclose(raw.points, user_mesh[1].points, atol=1e-4)
        assert len(raw.triangles) == user_mesh[1].n_cells


def _fps(face, drop=(), edit=None) -> FeaturePoints:
    coords = {k: reshape(face.fp_position(k))[0] for k in face.feature_points if k not in drop}
    if edit:
        edit(coords)
    return FeaturePoints.from_coords(coords, path="pts.json")


def test_missing_fapu_points_are_named(face, user_raw):
    with pytest.raises(MeshImportError, match=r"user_head\.obj: missing feature points for FAPU: ES needs 3\.5, 3\.6; "
                                              r"ENS needs 3\.5"):
        import_face(user_raw, _fps(face, drop=("3.5", "3.6")), template=face)


def test_degenerate_fapu_is_named(face, user_raw):
    def swap(c):
        c["8.3"], c["8.4"] = c["8.4"].copy(), c["8.3"].copy()

    with pytest.raises(MeshImportError, match=r"degenerate FAPU MW: 8\.3 - 8\.4 along x is -.*standard's axes"):
        import_face(user_raw, _fps(face, edit=swap), template=face)


def test_a_mesh_facing_the_other_way_gets_a_hint(face, tmp_path):
    turned = face.to_polydata()
    turned.points = np.asarray(turned.points) * [-1, 1, -1]  # turned 180 degrees about y: faces -z
    path = tmp_path / "turned.ply"
    turned.save(path)
    fps = FeaturePoints(path="ids.txt", vertices=dict(face.feature_points))
    with pytest.raises(MeshImportError, match=r"turned\.ply: degenerate FAPU ES: 3\.5 - 3\.6 along x is -.*facing \+z"):
        import_face(path, fps, template=face)


def test_a_point_far_from_any_vertex_is_named_with_its_distance(face, user_raw):
    def push(c):
        c["9.3"] = c["9.3"] + [0, 0, 40.0]

    with pytest.raises(MeshImportError, match=r"pts\.json, point 9\.3: feature point 9\.3 at .* is 40\.000 from the "
                                              r"nearest vertex .* the limit is"):
        import_face(user_raw, _fps(face, edit=push), template=face)


def test_a_vertex_id_beyond_the_mesh_names_file_and_line(face, user_raw):
    pts = parse_text("3.5 vertex 1\n3.6 vertex 99999999\n", "ids.txt")
    with pytest.raises(MeshImportError, match=r"ids\.txt:2: feature point 3\.6 names vertex 99999999, but .*user_head"
                                              r"\.obj has vertices 0\.\.\d+"):
        import_face(user_raw, pts, template=face)


def test_a_candide_file_with_its_own_mapping_imports_without_a_feature_file(face, tmp_path):
    """A .wfm laid out like CANDIDE-3, carrying a FEATURE POINTS section (here: the default face itself)."""
    pts = reshape(face.points)
    lines = ["# VERTEX LIST:", str(len(pts))] + [f"{x:.5f} {y:.5f} {z:.5f}" for x, y, z in pts]
    lines += ["# FACE LIST:", str(len(face.triangles))] + [f"{a} {b} {c}" for a, b, c in face.triangles]
    lines += ["# FEATURE POINTS:", str(len(face.feature_points))]
    lines += [f"{v} {k}" for k, v in face.feature_points.items()]
    lines += ["# END OF FILE"]
    path = tmp_path / "head.wfm"
    path.write_text("\n".join(lines) + "\n")
    user, report = import_face(path, None, template=face)
    assert user.feature_points == face.feature_points
    assert Fapu.from_feature_points(user.fp_positions()).ES == pytest.approx(1.12 * Fapu.from_feature_points(
        face.fp_positions()).ES, rel=1e-4)


def test_unreadable_meshes_are_named(tmp_path):
    import pyvista as pv

    with pytest.raises(MeshImportError, match=r"nothing\.obj: no such mesh file"):
        read_mesh(tmp_path / "nothing.obj")
    junk = tmp_path / "junk.ply"
    junk.write_bytes(b"this is not a ply file\n")
    with pytest.raises(MeshImportError, match=r"junk\.ply: pyvista cannot read this mesh \(vtkPLYReader failed\)"):
        read_mesh(junk)
    cloud = tmp_path / "cloud.vtk"
    pv.PolyData(np.random.default_rng(0).normal(size=(20, 3))).save(cloud)
    with pytest.raises(MeshImportError, match=r"cloud\.vtk: the mesh has no triangles"):
        read_mesh(cloud)


def test_the_mesh_file_s_own_colours_are_kept(face, tmp_path):
    mesh = face.to_polydata()
    colours = np.zeros((face.n_vertices, 3), np.uint8)
    colours[:, 1] = 200  # a green head
    mesh.point_data["RGB"] = colours
    path = tmp_path / "green.ply"
    mesh.save(path, texture="RGB")
    raw = read_mesh(path)
    assert raw.colors is not None and (raw.colors[:, 1] == 200).all()
    user, _ = import_face(raw, FeaturePoints(vertices=dict(face.feature_points)), template=face)
    assert (user.colors[:, 1] == 200).all() and (user.colors[:, 0] == 0).all()


def test_obj_vertex_ids_are_the_file_s_own_even_with_texture_coordinates(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0 \nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt .5 .5\n"
                    "f 1/1 2/2 3/3\nf 2/5 4/4 3/3\nf -1 -2 -3 -4\n")
    raw = read_mesh(path)
    np.testing.assert_array_equal(raw.points, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    assert raw.triangles.tolist() == [[0, 1, 2], [1, 3, 2], [3, 2, 1], [3, 1, 0]]
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nf 1 2 7\n")
    with pytest.raises(MeshImportError, match=r"bad\.obj:3: face corner '7' names no vertex"):
        read_mesh(bad)
