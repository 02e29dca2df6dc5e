"""Rig files: round trip, validation messages that name the field, building from a face, templates."""

from __future__ import annotations

import json

import numpy as np
import pytest

from muscles.faces.synthetic import synthetic_face
from muscles.rig import DEFAULT_RIG_PATH, OrbicularMuscle, ParallelMuscle, RigError
from muscles.rig_build import build_rig
from muscles.rig_file import default_rig, load_rig, rig_from_dict, save_rig


@pytest.fixture(scope="module")
def face():
    return synthetic_face()


@pytest.fixture(scope="module")
def rig(face):
    return build_rig(face)


def test_build_rig_derives_fapu_and_sizes_from_the_feature_points(face, rig):
    pts = face.fp_positions()
    assert rig.fapu.ES == pytest.approx((pts["3.5"][0] - pts["3.6"][0]) / 1024)
    assert rig.fapu.MW == pytest.approx((pts["8.3"][0] - pts["8.4"][0]) / 1024)
    brow = rig.muscle("brow_l_inner")
    assert isinstance(brow, ParallelMuscle) and brow.radius == pytest.approx(0.40 * rig.fapu.ES * 1024)
    mouth = rig.muscle("mouth_upper")
    assert isinstance(mouth, OrbicularMuscle)
    assert mouth.a == pytest.approx(27.5, rel=0.05)  # half the outer mouth width
    assert mouth.outer_ratio > 1 and mouth.frame[2, 2] > 0.9  # the normal points out of the face
    eye = rig.muscle("eyelid_upper_l")
    assert eye.a == pytest.approx(np.linalg.norm(pts["3.7"] - pts["3.11"]) / 2, rel=0.02)  # in the tilted plane
    assert eye.b == pytest.approx(np.linalg.norm(pts["3.1"] - pts["3.3"]) / 2, rel=0.05)


def test_the_same_face_gives_the_same_rig(face, rig):
    assert json.dumps(build_rig(face).to_dict()) == json.dumps(rig.to_dict())


def test_save_and_load_round_trip(tmp_path, rig):
    p = tmp_path / "r.json"
    save_rig(rig, p)
    back = load_rig(p)
    assert back.to_dict() == json.loads(json.dumps(rig.to_dict()))
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically, no temporary left behind


def _bad(rig, mutate):
    d = json.loads(json.dumps(rig.to_dict()))
    mutate(d)
    return d


@pytest.mark.parametrize(
    "mutate, message",
    [
        (lambda d: d["muscles"][0].__setitem__("radius", -1), r"muscles\[0\]\.radius: must be > 0"),
        (lambda d: d["muscles"][2].__setitem__("outer_ratio", 1.0), r"muscles\[2\]\.outer_ratio: must be > 1"),
        (lambda d: d["muscles"][1].__setitem__("faps", [3, 99]), r"muscles\[1\]\.faps\[1\]: must be a low-level FAP"),
        (lambda d: d["muscles"][1].__setitem__("point", "12.1"), r"muscles\[1\]\.point: '12.1' is not a feature point"),
        (lambda d: d["muscles"][0]["rules"].__setitem__("exclude", ["no_such_group"]), r"group 'no_such_group'"),
        (lambda d: d["muscles"][0]["rules"]["attenuate"].__setitem__("nose", 2), r"attenuate\.nose: must be in 0\.\.1"),
        (lambda d: d.__setitem__("version", 99), r"unsupported version 99"),
        (lambda d: d.pop("fapu"), r"fapu: is missing"),
        (lambda d: d["feature_points"].__setitem__("2.1", 10**9), r"feature_points\.2\.1: must be a vertex id"),
        (lambda d: d["muscles"][3].__setitem__("type", "spiral"), r"muscles\[3\]\.type: must be 'parallel' or"),
        (lambda d: d["muscles"][1].__setitem__("name", d["muscles"][0]["name"]), r"muscles\[1\]\.name: 'jaw' is used"),
        (lambda d: d["muscles"][2]["frame"].__setitem__(0, [2, 0, 0]), r"muscles\[2\]\.frame: must be orthonormal"),
        (lambda d: d["muscles"][0]["rules"]["fade"].__setitem__("nose", 0), r"rules\.fade\.nose: must be > 0"),
        (lambda d: d["muscles"][0]["rules"]["hold"].__setitem__("8.3", [1.5, 3]), r"hold\.8\.3\[0\]: must be in 0"),
        (lambda d: d["muscles"][0]["rules"]["hold"].__setitem__("8.3", 0.5), r"hold\.8\.3: must be \[factor, distance"),
        (lambda d: d["muscles"][0]["rules"].__setitem__("sometimes", []), r"unknown rule\(s\) sometimes"),
        (lambda d: d["muscles"][2].__setitem__("param", "t"), r"muscles\[2\]\.param: must be 'x' or 'angle'"),
    ],
)
def test_validation_names_the_field(rig, mutate, message):
    with pytest.raises(RigError, match=message):
        rig_from_dict(_bad(rig, mutate), "my.rig.json")


def test_a_parallel_muscle_may_not_exclude_its_own_point(rig):
    def mutate(d):
        m = next(m for m in d["muscles"] if m["name"] == "chin")
        m["rules"]["exclude"].append("chin")

    with pytest.raises(RigError, match="holds the muscle's own control point 2.10"):
        rig_from_dict(_bad(rig, mutate))


def test_load_rig_reports_json_syntax_with_line(tmp_path):
    p = tmp_path / "broken.json"
    p.write_text('{\n "format": "fba-studio-rig",\n "version": 1,,\n}')
    with pytest.raises(RigError, match=r"broken\.json:3:\d+: not valid JSON"):
        load_rig(p)
    with pytest.raises(RigError, match="no such rig file"):
        load_rig(tmp_path / "absent.json")


def test_template_carries_tuned_sizes_in_proportion_to_the_fapu(face, rig):
    tuned = rig_from_dict(json.loads(json.dumps(rig.to_dict())))
    tuned.muscle("chin").radius *= 1.3
    tuned.muscle("mouth_upper").outer_ratio = 3.1
    tuned.muscle("jaw").rules.fade["nose"] = 9.0
    bigger = synthetic_face()
    bigger.points = bigger.points * 1.2
    bigger.pivots = {k: v * 1.2 for k, v in bigger.pivots.items()}
    bigger.virtual_points = {k: v * 1.2 for k, v in bigger.virtual_points.items()}
    out = build_rig(bigger, template=tuned)
    assert out.muscle("chin").radius == pytest.approx(tuned.muscle("chin").radius * 1.2)
    assert out.muscle("mouth_upper").outer_ratio == pytest.approx(3.1)
    assert out.muscle("jaw").rules.fade["nose"] == pytest.approx(9.0 * 1.2)
    assert out.muscle("jaw").rules.hold["8.3"][1] == pytest.approx(rig.muscle("jaw").rules.hold["8.3"][1] * 1.2)
    assert out.muscle("jaw").hinge == pytest.approx(bigger.pivots["jaw"])
    assert out.muscle("mouth_upper").a == pytest.approx(rig.muscle("mouth_upper").a * 1.2)
    assert [c.faps for c in out.muscle("mouth_lower").controls] == [c.faps for c in rig.muscle("mouth_lower").controls]


def test_build_rig_leaves_out_muscles_whose_points_are_missing(face):
    f = synthetic_face()
    del f.feature_points["4.3"]
    f.missing["4.3"] = "test"
    r = build_rig(f)
    names = [m.name for m in r.muscles]
    assert "brow_l_middle" not in names and "brow_r_middle" in names


@pytest.mark.skipif(not DEFAULT_RIG_PATH.exists(), reason="default rig not generated yet")
def test_committed_default_rig_is_what_build_rig_makes_of_the_default_face():
    from muscles.faces.mesh import load_face

    committed = default_rig()
    rebuilt = build_rig(load_face(), face_ref=committed.face)
    a, b = committed.to_dict(), json.loads(json.dumps(rebuilt.to_dict()))
    stale = "assets/rigs/default.json is older than the default face: regenerate it with python -m muscles.rig_build"
    assert a["n_vertices"] == b["n_vertices"] and a["feature_points"] == b["feature_points"], stale
    assert a.keys() == b.keys()
    for k in a:
        if k == "muscles":
            for ma, mb in zip(a[k], b[k], strict=True):
                for key in ma:
                    if isinstance(ma[key], float):
                        assert ma[key] == pytest.approx(mb[key], rel=1e-9), (ma["name"], key)
                    elif key in ("centre", "frame"):
                        assert np.allclose(ma[key], mb[key])
                    else:
                        assert ma[key] == mb[key], (ma["name"], key)
        elif k == "fapu":
            assert a[k] == pytest.approx(b[k])
        elif k not in ("virtual_points", "eyes", "head", "fold_free"):  # fold_free: tests/test_check.py
            assert a[k] == b[k], k
