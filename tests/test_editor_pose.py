"""The editor's pose model, FAP filter and project file, headless (no Qt)."""

import json

import numpy as np
import pytest

from codec.faps import fap
from editor.panels.fap_filter import faps_of_feature_point, filter_faps
from editor.pose import PoseModel, PoseState, mirror_sign
from editor.project import Project, ProjectError, load_project


def test_set_fap_emits_once_and_noop_is_silent():
    pose = PoseModel()
    seen = []
    pose.changed.connect(lambda: seen.append(pose.values.copy()))
    pose.set_fap(3, 500)
    pose.set_fap(3, 500)
    assert len(seen) == 1 and seen[0][2] == 500


def test_set_frame_ignores_high_level_slots_in_the_vector():
    pose = PoseModel()
    v = np.arange(68)
    pose.set_frame(v, [1, 2, 30, 0], [1, 63, 0, 0, 0, 0])
    assert pose.values[0] == 0 and pose.values[1] == 0 and pose.values[67] == 67
    assert list(pose.viseme) == [1, 2, 30, 0] and pose.expression[1] == 63


def test_mirror_link_sets_the_twin_both_ways():
    pose = PoseModel()
    pose.mirror = True
    pose.set_fap(31, 200)  # raise_l_i_eyebrow
    assert pose.values[fap(32).index] == 200
    pose.set_fap(7, 120)  # stretch_r_cornerlip -> stretch_l_cornerlip
    assert pose.values[fap(6).index] == 120
    pose.set_fap(23, 1000)  # yaw_l_eyeball (+left) mirrors to yaw_r_eyeball looking right
    assert pose.values[fap(24).index] == -1000
    pose.mirror = False
    pose.set_fap(31, 50)
    assert pose.values[fap(32).index] == 200


def test_mirror_signs():
    assert mirror_sign(6) == 1 and mirror_sign(37) == 1 and mirror_sign(31) == 1
    assert mirror_sign(23) == -1 and mirror_sign(24) == -1
    with pytest.raises(KeyError, match="no left/right twin"):
        mirror_sign(3)


def test_highlevel_ranges_are_checked():
    pose = PoseModel()
    with pytest.raises(ValueError, match="expression.intensity1 = 64"):
        pose.with_expression(intensity1=64)
    s = pose.with_viseme(select1=2, blend=63)
    assert s.viseme == (2, 0, 63, 0)


def test_group_reset():
    pose = PoseModel()
    pose.set_fap(31, 100)
    pose.set_fap(3, 100)
    pose.restore(pose.with_group_reset(4))
    assert pose.values[30] == 0 and pose.values[2] == 100


def test_filter_by_name_number_and_feature_point():
    assert filter_faps("3") == [3]
    assert filter_faps("jaw") == [3, 14, 15]
    assert filter_faps("2.1") == [3, 14, 15] == faps_of_feature_point("2.1")
    assert set(filter_faps("eyebrow")) >= set(range(31, 39))
    assert len(filter_faps("")) == 68


def test_pose_state_json_roundtrip_and_errors():
    s = PoseState((0, 0, 120) + (0,) * 65, (1, 2, 30, 0), (1, 63, 0, 0, 0, 0))
    assert PoseState.from_json(json.loads(json.dumps(s.to_json()))) == s
    with pytest.raises(ValueError, match="pose.faps.nope"):
        PoseState.from_json({"faps": {"nope": 1}})
    with pytest.raises(ValueError, match="pose.expression.intensity1"):
        PoseState.from_json({"expression": {"intensity1": "x"}})


def test_project_roundtrip_relative_paths(tmp_path):
    (tmp_path / "rig.json").write_text("{}")
    pose = PoseState((0, 0, 7) + (0,) * 65, (0,) * 4, (0,) * 6)
    p = Project(face=None, rig=str(tmp_path / "rig.json"), pose=pose, extras={"timeline": {"keys": [1, 2]}})
    p.save(tmp_path / "a.fbaproj")
    raw = json.loads((tmp_path / "a.fbaproj").read_text())
    assert raw["rig"] == "rig.json" and raw["version"] == 1
    q = load_project(tmp_path / "a.fbaproj")
    assert q.pose == pose and q.extras == {"timeline": {"keys": [1, 2]}}
    assert q.rig == str(tmp_path / "rig.json") and q.face is None


@pytest.mark.parametrize(
    "text,match",
    [
        ("{", r"bad.fbaproj:1:2: not valid JSON"),
        ('{"format": "x", "version": 1}', "format: must be 'fba-studio-project', got 'x'"),
        ('{"format": "fba-studio-project", "version": 9}', "unsupported project version 9"),
        ('{"format": "fba-studio-project", "version": 1, "rig": 3}', "'rig' must be a path"),
        ('{"format": "fba-studio-project", "version": 1, "pose": {"faps": {"open_jaw": 1.5}}}', "pose.faps.open_jaw"),
        ('{"format": "fba-studio-project", "version": 1, "colour": 1}', "unknown field"),
    ],
)
def test_project_errors_name_file_and_field(tmp_path, text, match):
    (tmp_path / "bad.fbaproj").write_text(text)
    with pytest.raises(ProjectError, match=match):
        load_project(tmp_path / "bad.fbaproj")
