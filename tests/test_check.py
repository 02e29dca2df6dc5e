"""`fba face check` (muscles.faces.check): the three defects, the fold-free sweep, the rig's fold_free field."""

from __future__ import annotations

import json

import numpy as np
import pytest

from codec.faps import fap
from muscles.cli.main import main
from muscles.deform import Deformer
from muscles.faces.check import LID_MARGIN, FaceChecker, check_face, fold_free_ranges, library_use
from muscles.rig import DEFAULT_RIG_PATH, RigError
from muscles.rig_build import load_face_and_rig
from muscles.rig_file import load_rig, rig_from_dict, save_rig


@pytest.fixture(scope="module")
def default():
    face, rig = load_face_and_rig()
    d = Deformer(face, rig)
    return d, FaceChecker(d)


def test_the_neutral_face_has_no_defects(default):
    d, ck = default
    got = ck.defects(d.points0.copy())
    assert (got.flipped, got.lid_vertices, got.lip_depth) == (0, 0, 0.0) and got.ok


def test_a_folded_triangle_is_counted(default):
    d, ck = default
    pts = d.points0.copy()
    a, b, c = ck.tris[len(ck.tris) // 2]
    pts[a] = pts[b] + pts[c] - pts[a]  # reflect one corner through the opposite edge's midpoint: flipped
    assert ck.flipped(pts)[0] >= 1


def test_a_lid_vertex_pushed_into_the_eyeball_is_counted_with_its_depth(default):
    d, ck = default
    e = ck.eyes[0]
    pts = d.points0.copy()
    v = e.lids[0]
    to = pts[v] - e.pivot
    radius = float(e.surface(to[None])[0])
    pts[v] = e.pivot + to / np.linalg.norm(to) * (radius - 0.3)
    n, depth = ck.lid_penetration(pts)
    assert n == 1 and depth == pytest.approx(0.3 + LID_MARGIN, abs=1e-6)


def test_the_eyeball_centre_follows_the_eye_turning_and_the_head(default):
    """A turned eye and a turned head move the sphere with them: no false lid hits, as at rest."""
    d, ck = default
    f = np.zeros(68)
    f[fap("yaw_l_eyeball").number - 1] = 40000
    f[fap("head_yaw").number - 1] = 30000
    assert ck.lid_penetration(d.deform(f))[0] == 0


def test_lower_lip_raised_through_the_upper_lip_is_measured(default):
    d, ck = default
    pts = d.points0.copy()
    lower = d.rig.groups["lower_lip"]
    mid = lower[np.argmin(np.abs(pts[lower, 0]))]
    pts[mid, 1] += 3.0
    assert ck.lip_overlap(pts) > 2.0


def test_a_lower_lip_tucked_behind_the_upper_lip_is_not_a_crossing(default):
    """Seen from the front, a lower-lip vertex that rises behind the upper lip (into the mouth) is above the upper
    lip's lowest point; it has not passed through the upper lip's surface, which is what the check counts."""
    d, ck = default
    p0, tris = d.points0, np.asarray(d.face.triangles)
    mid = ck._lips[1][np.argmin(np.abs(p0[ck._lips[1], 0]))]  # the lower lip's middle
    sleeve = d.rig.groups["upper_lip_inner"]  # the upper lip's inside, facing the mouth
    u = sleeve[np.argmin(np.abs(p0[sleeve, 0]) + np.abs(p0[sleeve, 1] - (p0[mid, 1] + 3.0)))]
    around = tris[(tris == u).any(axis=1)]
    n = np.cross(p0[around[:, 1]] - p0[around[:, 0]], p0[around[:, 2]] - p0[around[:, 0]]).sum(axis=0)
    pts = p0.copy()
    pts[mid] = p0[u] + 0.5 * n / np.linalg.norm(n)  # half a millimetre into the mouth behind the upper lip
    assert pts[mid, 1] > p0[mid, 1] + 2.0
    assert ck._lip_overlap(pts)[np.nonzero(ck._lips[1] == mid)[0]] > 2.0  # the front view sees it above
    assert ck.lip_overlap(pts) == 0.0
    pts[mid] = p0[mid] + [0.0, 3.0, 0.0]  # straight up it is inside the upper lip: counted
    assert ck.lip_overlap(pts) > 2.0


def test_fold_free_limit_is_where_the_first_defect_appears(default):
    """At the found limit the FAP is clean, a little beyond it it is not (the limit is not just a guess)."""
    d, ck = default
    got = fold_free_ranges(d, ck)
    n = fap("lift_l_cheek").number
    lo, hi = got[n]
    assert lo == 0 and 0 < hi < fap(n).max_value
    f = np.zeros(68)
    f[n - 1] = hi
    assert ck.defects(d.deform(f)).fold_free
    f[n - 1] = hi + fap(n).max_value / 200
    assert not ck.defects(d.deform(f)).fold_free
    assert set(got) == set(d.supported_faps)


def test_the_sweep_covers_the_range_a_decoder_accepts(default):
    """thrust_jaw is 0..600 in the FAP table, but the program accepts −600 (a jaw that goes back, `DECODER_RANGES`):
    its fold-free span reaches back too, so a fitted −300 is not shown as outside it (it was 0..541)."""
    d, ck = default
    n = fap("thrust_jaw").number
    lo, hi = fold_free_ranges(d, ck)[n]
    assert fap(n).min_value == 0 and fap(n).accepted_range[0] <= lo < -100 and hi > 100
    f = np.zeros(68)
    f[n - 1] = lo
    assert ck.defects(d.deform(f)).fold_free


@pytest.mark.skipif(not DEFAULT_RIG_PATH.exists(), reason="default rig not generated yet")
def test_committed_rig_holds_the_fold_free_ranges_of_todays_deformation(default):
    d, ck = default
    got = fold_free_ranges(d, ck)
    stale = "assets/rigs/default.json's fold_free is stale: regenerate it with python -m muscles.rig_build"
    assert set(got) == set(d.rig.fold_free), stale
    for n, (lo, hi) in got.items():
        tol = 1 + fap(n).max_value / 500  # the bisection's resolution, with room for another CPU's rounding
        assert abs(lo - d.rig.fold_free[n][0]) <= tol and abs(hi - d.rig.fold_free[n][1]) <= tol, (fap(n).name, stale)


@pytest.mark.skipif(not DEFAULT_RIG_PATH.exists(), reason="default rig not generated yet")
def test_each_faps_fold_free_range_covers_what_the_libraries_use_of_it(default):
    """Issue 13: on the built-in head every FAP swept alone stays fold-free over the values the libraries send
    (the committed ranges are today's: the test above checks them against the deformation)."""
    d, _ = default
    outside = [f"{fap(n).name}: library {lo:g}..{hi:g}, fold-free {d.rig.fold_free[n][0]}..{d.rig.fold_free[n][1]}"
               for n, (lo, hi) in library_use().items()
               if n in d.rig.fold_free and not d.rig.fold_free[n][0] <= lo <= hi <= d.rig.fold_free[n][1]]  # fmt: skip
    assert not outside, outside


def test_fold_free_field_round_trips_and_is_validated(tmp_path, default):
    d, _ = default
    rig = d.rig
    p = tmp_path / "r.json"
    save_rig(rig, p)
    back = load_rig(p)
    assert back.fold_free == rig.fold_free and back.fold_free[3][0] == 0
    base = json.loads(p.read_text())
    for bad, message in [
        ({"no_such_fap": [0, 1]}, "fold_free.no_such_fap: 'no_such_fap' is not a FAP name"),
        ({"open_jaw": [0]}, "fold_free.open_jaw: must be [lo, hi]"),
        ({"open_jaw": [0, 1.5]}, "fold_free.open_jaw: must be [lo, hi]"),
        ({"open_jaw": [-10, 100]}, "fold_free.open_jaw: must satisfy 0 <= lo <= 0 <= hi <= 4320"),
        ({"head_yaw": [5, 100]}, "fold_free.head_yaw: must satisfy"),
        ({"3": [0, 100]}, "must be a low-level FAP's name"),
        ([1, 2], "fold_free: must be an object"),
    ]:
        with pytest.raises(RigError, match=None) as e:
            rig_from_dict({**base, "fold_free": bad}, "r.json")
        assert message in str(e.value)
    del base["fold_free"]
    assert rig_from_dict(base).fold_free == {}  # optional: an older rig simply has none


def test_check_report_and_command(capsys, default):
    d, _ = default
    rep = check_face(d, sweep=False)
    assert {"joy", "aa", "PP", "open_jaw 600", "head yaw +30°", "inner brows up 250"} <= set(rep["poses"])
    assert len(rep["poses"]) == 6 + 14 + 8
    code = main(["face", "check", "--no-sweep", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["poses"] == rep["poses"] and code == (0 if rep["ok"] else 1)
    main(["face", "check"])
    text = capsys.readouterr().out
    assert "fold-free" in text and "lift_l_cheek" in text and "open_jaw 600" in text


def test_the_library_and_the_common_motions_are_clean_on_the_built_in_face(default):
    """Issue 13's must-show on the built-in face: every expression and viseme at full intensity, open_jaw 600,
    corners up 200, inner brows up 250, both lids closed — no fold, no lid in an eye, no lip through the other.
    (Head turns: tests/test_neck.py, which says what is left.)"""
    d, _ = default
    rep = check_face(d, sweep=False)
    skip = ("head ",)
    bad = {k: p for k, p in rep["poses"].items() if not k.startswith(skip) and not p["ok"]}
    assert not bad  # 928 flipped triangles over 13 of 16 poses before issue 13
