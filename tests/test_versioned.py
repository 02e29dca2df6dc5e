"""Every versioned file format goes through the one header rule (muscles/versioned.py); old files still load."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import editor.pose
import editor.project
import editor.sequence.autosave
import editor.sequence.model
import editor.user_library
import muscles.faces.featurefile
import muscles.faces.mesh
import muscles.keyframes
import muscles.photo.face
import muscles.resolve
import muscles.rig
import muscles.rig_file
from codec.errors import FbaError
from muscles.versioned import FORMATS, Format, declare

ROOT = Path(__file__).resolve().parents[1]


def _json(tmp_path: Path, doc: dict, name: str = "f.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def _load_library(p: Path):
    return muscles.resolve.load_library(p, ROOT / "assets" / "library" / "expressions.json")


def _load_face(p: Path):
    import numpy as np

    arrays = dict(np.load(ROOT / "assets" / "faces" / "default" / "face.npz"))
    arrays["format_version"] = np.array(json.loads(p.read_text())["version"])
    arrays["format"] = np.array(json.loads(p.read_text())["format"])
    np.savez(p.with_suffix(".npz"), **arrays)
    return muscles.faces.mesh.load_face(p.with_suffix(".npz"))


#: format -> a loader taking a path to a JSON document (the face, an .npz, gets its header from one)
LOADERS = {
    "fba-studio-rig": muscles.rig_file.load_rig,
    "fba-studio-library": _load_library,
    "fba-studio.keytrack": lambda p: muscles.keyframes.KeyTrack.from_dict(json.loads(p.read_text()), str(p)),
    "fba-studio.sequence": lambda p: editor.sequence.model.SequenceDocument.from_dict(json.loads(p.read_text())),
    "fba-feature-points": muscles.faces.featurefile.read_feature_points,
    "fba-photo-face": muscles.photo.face.load_photo_face,
    "fba-studio-recovery": editor.sequence.autosave.RecoveryStore.read,
    "fba-studio-poses": editor.user_library.load_pose_library,
    "fba-studio-project": editor.project.load_project,
    "fba-studio-face": _load_face,
}


def test_every_declared_format_has_a_loader_here():
    assert set(FORMATS) == set(LOADERS)


@pytest.mark.parametrize("name", sorted(LOADERS))
def test_each_format_checks_its_header_through_the_one_rule(tmp_path, name):
    fmt = FORMATS[name]
    too_new = _json(tmp_path, {"format": name, "version": fmt.version + 98})
    what = f"{fmt.title} version" if fmt.title else "version"
    with pytest.raises(Exception, match=f"unsupported {what} {fmt.version + 98} .this program reads"):
        LOADERS[name](too_new)
    other = _json(tmp_path, {"format": "something-else", "version": 1}, "other.json")
    with pytest.raises(Exception, match=f"format: must be '{name}', got 'something-else'"):
        LOADERS[name](other)


def test_the_rule_itself():
    f = Format("x-test", 3, oldest=2, title="test")
    assert f.header() == {"format": "x-test", "version": 3}
    assert f.problem({"format": "x-test", "version": 2}) is None
    assert f.problem({"schema": "x-test", "version": 3}) is None  # the old spelling of the key
    assert f.problem({"format": "x-test", "version": 1}) == "unsupported test version 1 (this program reads 2..3)"
    assert f.problem({"format": "x-test", "version": True}).startswith("unsupported test version True")
    assert f.problem([1]) == "expected a JSON object at the top level, got list"
    with pytest.raises(ValueError, match="declared twice"):
        declare("fba-studio-rig", 2)


def test_read_names_file_and_line(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"format": "x",\n  oops}')
    with pytest.raises(FbaError, match=r"bad.json:2:3: not valid JSON"):
        Format("x", 1).read(p)


@pytest.mark.parametrize("load, what", [
    (lambda p: muscles.rig_file.load_rig(p), "no such rig file"),
    (lambda p: __import__("editor.project", fromlist=["x"]).load_project(p), "no such project file"),
    (lambda p: __import__("editor.user_library", fromlist=["x"]).load_pose_library(p), "no such pose library"),
])  # fmt: skip
def test_every_reader_says_the_same_things_in_the_same_words(tmp_path, load, what):
    """One reader (`read_json`) behind every JSON file: missing, not UTF-8, bad JSON named by line:column."""
    with pytest.raises(Exception, match=f"nothing.json: {what}"):
        load(tmp_path / "nothing.json")
    (tmp_path / "latin.json").write_bytes(b'{"name": "caf\xe9"}')
    with pytest.raises(Exception, match=r"latin.json: not UTF-8 text \(byte 13\)"):
        load(tmp_path / "latin.json")
    (tmp_path / "bad.json").write_text("{\n  oops}")
    with pytest.raises(Exception, match=r"bad.json:2:3: not valid JSON"):
        load(tmp_path / "bad.json")


# --- old files: as written by the versions before the one rule ---------------------------------------------
def test_committed_files_load():
    muscles.rig_file.load_rig(ROOT / "assets" / "rigs" / "default.json")
    lib = ROOT / "assets" / "library"
    muscles.resolve.load_library(lib / "visemes.json", lib / "expressions.json")
    muscles.faces.mesh.load_face(ROOT / "assets" / "faces" / "default" / "face.npz")
    muscles.photo.face.load_photo_face(ROOT / "assets" / "photo" / "astronaut.json")


def test_tracks_and_sequences_spelt_with_schema_still_load():
    track = {"schema": "fba-studio.keytrack", "version": 1, "length": 10, "fps": "25", "name": "t", "keys": []}
    assert muscles.keyframes.KeyTrack.from_dict(track).length == 10
    seq = {"schema": "fba-studio.sequence", "version": 1, "track": track, "source": None}
    assert editor.sequence.model.SequenceDocument.from_dict(seq).track.length == 10
    assert editor.sequence.model.SequenceDocument.from_dict(seq).to_dict()["format"] == "fba-studio.sequence"


def test_other_formats_as_written_before_load(tmp_path):
    poses = _json(tmp_path, {"format": "fba-studio-poses", "version": 1, "poses": {}}, "poses.json")
    assert editor.user_library.load_pose_library(poses).names() == []
    project = _json(tmp_path, {"format": "fba-studio-project", "version": 1, "face": None, "rig": None,
                               "library": None, "pose": editor.pose.PoseState.neutral().to_json(), "extras": {}},
                    "p.fbaproj")  # fmt: skip
    assert editor.project.load_project(project).face is None
    fp = _json(tmp_path, {"format": "fba-feature-points", "version": 1, "units": "mm", "points": {"2.1": [0, -60, 80]}})
    assert "2.1" in muscles.faces.featurefile.read_feature_points(fp).coords
    rec = editor.sequence.autosave.RecoveryStore(tmp_path / "rec", pid=7).write({"format": "fba-studio-project"}, None)
    assert editor.sequence.autosave.RecoveryStore.read(rec).pid == 7
