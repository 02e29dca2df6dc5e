"""The ICT-FaceKit head: getting its files (no network here), converting it, its feature points and its rig.

The kit's files are read from ``../shared/fixtures/ict-facekit`` (FBA_STUDIO_DATA); the tests skip, saying
why, where that folder is absent. No test touches the network: where a download would be tried, the kit's
URLs point at a port nothing listens on.
"""

from __future__ import annotations

import dataclasses
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

from codec.fdp import FEATURE_POINT_IDS
from muscles.faces import fetch
from muscles.faces.fetch import ICT, FetchError

KIT_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "fixtures" / "ict-facekit"
OBJ = KIT_DIR / "generic_neutral_mesh.obj"
needs_kit = pytest.mark.skipif(not OBJ.is_file(), reason=f"ICT-FaceKit fixtures not found at {KIT_DIR}")
UNREACHABLE = "http://127.0.0.1:9/"  # the discard port: a connection is refused at once


def kit_v_lines_mm() -> np.ndarray:
    """The kit's vertices read independently: the ``v`` lines in file order, cm -> mm."""
    rows = [ln.split()[1:4] for ln in OBJ.read_text().splitlines() if ln.startswith("v ")]
    return np.array(rows, dtype=np.float64) * 10.0


@pytest.fixture(scope="module")
def ict(tmp_path_factory):
    """(face, rig, deformer) of the ICT head, converted into a temporary cache from the fixture files."""
    if not OBJ.is_file():
        pytest.skip(f"ICT-FaceKit fixtures not found at {KIT_DIR}")
    from muscles.deform import Deformer
    from muscles.rig_build import load_face_and_rig

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
        mp.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("cache")))
        face, rig = load_face_and_rig("ict-facekit")
        yield face, rig, Deformer(face, rig)


@pytest.fixture
def offline(monkeypatch, tmp_path):
    """No FBA_STUDIO_DATA, an empty user cache, and a kit whose URLs lead nowhere."""
    monkeypatch.delenv("FBA_STUDIO_DATA", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    kit = dataclasses.replace(ICT, base_url=UNREACHABLE, urls={"LICENSE": UNREACHABLE + "LICENSE"})
    monkeypatch.setitem(fetch.KITS, ICT.name, kit)
    return kit


# ----------------------------------------------------------------------------------------------- getting
@needs_kit
def test_files_in_fba_studio_data_are_used_without_downloading(monkeypatch, tmp_path):
    monkeypatch.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    kit = dataclasses.replace(ICT, base_url=UNREACHABLE, urls={"LICENSE": UNREACHABLE + "LICENSE"})
    paths, got = fetch.fetch(kit)
    assert got == []
    assert {p.parent for p in paths.values()} == {KIT_DIR}
    assert "Permission is hereby granted" in fetch.licence_text(kit, paths)


@needs_kit
def test_a_corrupted_file_is_refused_naming_it(monkeypatch, tmp_path):
    for f in ICT.required:
        shutil.copy(KIT_DIR / f, tmp_path / f)
    bad = tmp_path / "vertex_indices.json"
    data = bytearray(bad.read_bytes())
    data[100] ^= 1
    bad.write_bytes(bytes(data))
    monkeypatch.setenv("FBA_STUDIO_DATA", str(tmp_path))
    with pytest.raises(FetchError, match=r"vertex_indices\.json: checksum wrong"):
        fetch.fetch(ICT)
    with pytest.raises(FetchError, match=r"vertex_indices\.json: checksum wrong"):
        fetch.local_files(ICT)


def test_offline_without_the_files_is_one_line_naming_what_and_where(offline, tmp_path, capsys):
    from muscles.cli.main import main

    assert main(["face", "get", "ict-facekit"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "generic_neutral_mesh.obj is missing" in err and str(tmp_path / "cache") in err
    assert "FBA_STUDIO_DATA" in err
    assert not list((tmp_path / "cache").rglob("*.obj"))  # nothing half-written left behind


def test_a_folder_named_by_fba_studio_data_without_the_files_says_so(monkeypatch, tmp_path):
    monkeypatch.setenv("FBA_STUDIO_DATA", str(tmp_path))
    with pytest.raises(FetchError, match=r"generic_neutral_mesh\.obj is not in .*FBA_STUDIO_DATA"):
        fetch.fetch(ICT)


def test_the_face_by_name_without_the_files_says_how_to_get_them(offline):
    from muscles.rig_build import load_face_and_rig

    with pytest.raises(FetchError, match="fba face get ict-facekit"):
        load_face_and_rig("ict-facekit")


@needs_kit
def test_fba_face_get_with_fba_studio_data(monkeypatch, tmp_path, capsys):
    from muscles.cli.main import main

    monkeypatch.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert main(["face", "get", "ict-facekit"]) == 0
    assert "ict-facekit: ready (26719 vertices" in capsys.readouterr().out
    assert list((tmp_path / "fba-studio" / "ict-facekit").glob("ict-facekit-*.face.npz"))  # converted, cached


# ----------------------------------------------------------------------------------------------- converting
def test_the_kit_order_and_units_are_kept(ict):
    face, _, _ = ict
    assert face.n_vertices == 26719
    assert np.array_equal(face.points, kit_v_lines_mm())


def test_parts_are_groups_from_the_kits_ranges(ict):
    face, rig, _ = ict
    g = face.groups
    assert np.array_equal(g["skin"], np.arange(0, 11248))
    assert np.array_equal(g["mouth_interior"], np.arange(11248, 13294))
    assert np.array_equal(g["eyeball_l"], np.arange(21451, 23021))  # +x is the face's own left
    assert np.array_equal(g["eyeball_r"], np.arange(23021, 24591))
    teeth = np.union1d(g["teeth_upper"], g["teeth_lower"])
    assert set(range(17039, 21451)) <= set(teeth.tolist())
    assert not np.intersect1d(g["teeth_upper"], g["teeth_lower"]).size
    for s in "lr":
        assert set(g[f"pupil_{s}"]) <= set(g[f"iris_{s}"]) <= set(g[f"eyeball_{s}"])
        assert rig.attached[f"lashes_upper_{s}"] == f"eyelid_upper_{s}"  # lashes ride on their lids
        assert len(g[f"lashes_upper_{s}"]) and len(g[f"lashes_lower_{s}"])
    up, lo = face.points[g["teeth_upper"]], face.points[g["teeth_lower"]]
    assert np.median(up[:, 1]) > np.median(lo[:, 1])
    assert not np.intersect1d(g["tongue"], teeth).size
    # the shells over the eyes are not drawn (they would hide the eyes); their vertices are kept
    assert not np.isin(face.triangles, np.arange(24591, 25351)).any()


def test_the_inside_of_the_mouth_darkens_with_depth(ict):
    """Lit by a headlight alone, the back of an open mouth would be as bright as the lips (a pink wall)."""
    face, _, _ = ict
    lum = face.colors.astype(float).sum(axis=1)
    z = face.points[:, 2]
    for part in (face.groups["tongue"], np.union1d(face.groups["teeth_upper"], face.groups["teeth_lower"])):
        front, back = part[z[part] > np.percentile(z[part], 90)], part[z[part] < np.percentile(z[part], 10)]
        assert lum[back].mean() < 0.6 * lum[front].mean()
    assert lum[face.groups["tongue"]].min() >= lum[face.groups["mouth_interior"]].min()  # never below the socket


def test_all_84_feature_points_and_the_parts_they_sit_on(ict):
    face, rig, _ = ict
    assert set(face.feature_points) | set(face.virtual_points) == set(FEATURE_POINT_IDS)
    g = {k: set(v.tolist()) for k, v in face.groups.items()}
    fp = face.feature_points
    assert fp["3.5"] in g["pupil_l"] and fp["3.6"] in g["pupil_r"]
    assert {fp["9.8"], fp["9.10"]} <= g["teeth_upper"] and {fp["9.9"], fp["9.11"]} <= g["teeth_lower"]
    assert {fp[k] for k in ("6.1", "6.2", "6.3", "6.4")} <= g["tongue"]
    assert fp["2.2"] in g["upper_lip"] and fp["2.3"] in g["lower_lip"]
    assert fp["2.2"] != fp["2.3"]  # the kit's lips are apart
    p = face.points
    assert p[fp["3.5"], 0] > 0 > p[fp["3.6"], 0] and p[fp["8.3"], 0] > 0 > p[fp["8.4"], 0]
    # FAPU from the face's own points: an adult head (ES0 about 64 mm, IRISD0 about 10 mm)
    assert 55 < rig.fapu["ES"] * 1024 < 75 and 7 < rig.fapu["IRISD"] * 1024 < 14


def test_the_point_table_is_the_projects_data(ict):
    from muscles.faces.ict_points import FEATURE_POINTS

    face, _, _ = ict
    for k, (v, why) in FEATURE_POINTS.items():
        assert face.feature_points[k] == v
        assert why.startswith(("Multi-PIE landmark", "picked:", "laid over:", "the mirror image"))
    import json

    landmarks = json.loads((KIT_DIR / "vertex_indices.json").read_text())["idx_to_landmark_verts"]
    for k, (v, why) in FEATURE_POINTS.items():
        if why.startswith("Multi-PIE landmark"):
            assert landmarks[int(why.split()[-1])] == v, k


# ----------------------------------------------------------------------------------------------- rig
def test_every_low_level_fap_is_supported_on_the_ict_head(ict):
    _, _, d = ict
    assert d.unsupported_faps == {}


def test_the_ict_rig_keeps_fold_free_ranges_measured_once(ict, monkeypatch):
    """The sliders' default spans: each FAP's fold-free range, swept once and cached beside the face (on the
    ICT head the corner raise folds the cheek from about 300 of 1200). A second load reads the cache."""
    from codec.faps import fap
    from muscles.faces import check
    from muscles.rig_build import load_face_and_rig

    face, rig, d = ict
    assert set(rig.fold_free) == {n for n in d.supported_faps if n > 2}
    n = fap("raise_l_cornerlip").number
    lo, hi = rig.fold_free[n]
    assert lo < 0 < hi < fap(n).max_value
    ck = check.FaceChecker(d)
    v = np.zeros(68)
    v[n - 1] = hi
    assert ck.defects(d.deform(v)).fold_free
    v[n - 1] = hi + 20
    assert not ck.defects(d.deform(v)).fold_free

    def no_sweep(*a, **k):
        raise AssertionError("the ranges were swept again")

    with monkeypatch.context() as m:
        m.setattr(check, "fold_free_ranges", no_sweep)
        assert load_face_and_rig("ict-facekit")[1].fold_free == rig.fold_free
    # a FAP range that changes (a decoder's, `DECODER_RANGES`) is swept again, not read from a stale cache
    import codec.faps

    monkeypatch.setitem(codec.faps.DECODER_RANGES, fap("thrust_jaw").number, (-100, 600))
    assert load_face_and_rig("ict-facekit")[1].fold_free[fap("thrust_jaw").number][0] >= -100


def test_key_invariant_on_the_ict_head(ict):
    """The built-in face's checker (tests/test_deform.py), run on the ICT head."""
    from tests.test_deform import test_key_invariant_for_every_supported_translation_fap as check

    check(ict)


def test_jaw_carries_lower_teeth_gums_and_tongue_and_leaves_the_upper_teeth(ict):
    face, _, d = ict
    v = np.zeros(68)
    v[2] = 400  # open_jaw
    pts = d.deform(v)
    moved = np.linalg.norm(pts - face.points, axis=1)
    g = face.groups
    assert moved[g["teeth_upper"]].max() == 0.0
    assert np.median(moved[g["gums_lower"]]) > 3 and np.median(moved[g["teeth_lower"]]) > 3
    assert np.median(moved[g["tongue"]]) > 3


def test_eyes_turn_with_their_iris_and_lids_carry_their_lashes(ict):
    face, _, d = ict
    g = face.groups
    v = np.zeros(68)
    v[22] = 20000  # yaw_l_eyeball
    pts = d.deform(v)
    assert np.linalg.norm(pts[g["iris_l"]] - face.points[g["iris_l"]], axis=1).min() > 0
    assert np.abs(pts[g["eyeball_r"]] - face.points[g["eyeball_r"]]).max() == 0
    v = np.zeros(68)
    v[18] = 600  # close_t_l_eyelid
    pts = d.deform(v)
    assert np.median(face.points[g["lashes_upper_l"], 1] - pts[g["lashes_upper_l"], 1]) > 1.0


# ----------------------------------------------------------------------------------------------- commands
def test_fba_pose_writes_the_kits_vertices_in_order_in_mm(ict, tmp_path, monkeypatch):
    from muscles.cli.main import main

    monkeypatch.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    out = tmp_path / "neutral.ply"
    assert main(["pose", "--face", "ict-facekit", str(out)]) == 0
    data = out.read_bytes()
    head_end = data.index(b"end_header\n") + len(b"end_header\n")
    n = int(data[:head_end].split(b"element vertex ")[1].split(b"\n")[0])
    assert n == 26719
    rec = struct.Struct("<3f3B")
    xyz = np.array([rec.unpack_from(data, head_end + i * rec.size)[:3] for i in range(n)])
    assert np.allclose(xyz, kit_v_lines_mm(), atol=1e-3)


def test_face_info_shows_the_kits_licence(ict, tmp_path, monkeypatch, capsys):
    from muscles.cli.main import main

    monkeypatch.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert main(["face", "info", "--face", "ict-facekit"]) == 0
    out = capsys.readouterr().out
    assert "ICT-FaceKit" in out and "Permission is hereby granted" in out and "26719 vertices" in out


def test_attached_groups_round_trip_in_the_rig_file_and_are_checked(ict, tmp_path):
    import copy

    from muscles.rig import RigError
    from muscles.rig_file import load_rig, save_rig

    _, rig, _ = ict
    save_rig(rig, tmp_path / "ict.json")
    assert load_rig(tmp_path / "ict.json").attached == rig.attached == {
        f"lashes_{h}_{s}": f"eyelid_{h}_{s}" for h in ("upper", "lower") for s in "lr"}
    bad = copy.deepcopy(rig)
    bad.attached = {"lashes_upper_l": "no_such_group"}
    with pytest.raises(RigError, match="attached.lashes_upper_l.*no_such_group"):
        save_rig(bad, tmp_path / "bad.json")


def _vec1080() -> np.ndarray:
    v = np.zeros(68)
    v[18] = v[19] = 1080  # close_t_l/r_eyelid
    return v


def test_riders_move_as_their_anchors(ict):
    face, _, d = ict
    v = np.zeros(68)
    v[18] = 1024  # close_t_l_eyelid, fully
    pts = d.deform(v)
    r, a, w = d._riders.riders, d._riders.anchors, d._riders.weights
    assert np.allclose(w.sum(axis=1), 1.0) and (w >= 0).all()
    moved = np.einsum("rk,rkc->rc", w, pts[a] - face.points[a])
    assert np.allclose(pts[r] - face.points[r], moved)
    upper = np.isin(r, face.groups["lashes_upper_l"])
    # the lashes follow the skin they grow from (their cards' vertices on skin vertices), whatever its group:
    # following the lid group, those beside the inner corner (whose margin the group leaves out) moved 2.4 mm
    # further than their roots at close_t 1080 and hung below the margin
    from scipy.spatial import cKDTree

    roots = np.unique(a[upper])
    assert np.isin(roots, face.groups["skin"]).all()
    assert cKDTree(face.points[r]).query(face.points[roots])[0].max() < 1e-6  # each lies under a lash vertex
    on = np.nonzero(upper & (cKDTree(face.points[roots]).query(face.points[r])[0] < 1e-6))[0]
    assert len(on) > 20
    closed = d.deform(_vec1080())
    assert np.abs(closed[r[on]] - closed[a[on, 0]]).max() < 1e-9  # a root stays on its skin vertex
    # a lash goes down with the lid margin: as far as the margin's own vertices, not the skin above them
    assert np.median(face.points[r[upper], 1] - pts[r[upper], 1]) > 2.0


def test_the_jaw_ends_at_the_mouth_line(ict):
    """The warp laid the default face's jaw over part of the upper lip; the lower-lip muscles then folded it."""
    face, _, _ = ict
    g, fp, p = face.groups, face.feature_points, face.points
    assert not np.intersect1d(g["jaw"], g["upper_lip"]).size and not np.intersect1d(g["chin"], g["upper_lip"]).size
    mouth_y = (p[fp["2.2"], 1] + p[fp["2.3"], 1]) / 2
    near = g["jaw"][np.abs(p[g["jaw"], 0]) < abs(p[fp["2.4"], 0]) - 2]  # between the corners
    near = near[p[near, 2] > p[fp["8.3"], 2] - 10]  # on the face, not the socket's back
    assert (p[near, 1] < mouth_y + 0.5).all()


def test_no_iris_shows_through_the_closed_lids(ict):
    from muscles.faces.check import FaceChecker, eyes_closed_value

    face, rig, d = ict
    ck = FaceChecker(d)
    v = np.zeros(68)
    v[[18, 19]] = eyes_closed_value(rig, d.points0)  # close_t_l/r_eyelid
    assert ck.iris_showing(d.points0.copy()) > 0
    assert ck.iris_showing(d.deform(v)) == 0
