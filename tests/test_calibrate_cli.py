"""`fba face features / calibrate / import` end to end: files written, the rig points at its face, one-line errors."""

from __future__ import annotations

import numpy as np
import pytest

from muscles.cli.calibrate import face_path_for, load_face_and_rig
from muscles.cli.main import main
from muscles.faces.featurefile import read_feature_points
from muscles.faces.mesh import load_face


def fba(*argv: str) -> int:
    """The real `fba` command line."""
    return main(list(argv))


@pytest.fixture(scope="module")
def face():
    return load_face()


def test_features_then_calibrate_writes_a_rig_that_loads_with_its_face(face, tmp_path, capsys):
    fp = tmp_path / "big.txt"
    assert fba("face", "features", str(fp), "--scale", "1.2") == 0
    pts = read_feature_points(fp)
    assert len(pts.coords) == len(face.fp_positions())
    np.testing.assert_allclose(pts.coords["3.5"], 1.2 * face.fp_position("3.5"))
    out = tmp_path / "big.json"
    assert fba("face", "calibrate", str(fp), str(out)) == 0
    text = capsys.readouterr().out
    assert "FAPU0 (mm): ES0" in text and f"wrote {out}" in text
    assert face_path_for(out).is_file()
    big_face, big_rig = load_face_and_rig(out)
    assert big_rig.face == face_path_for(out).name
    np.testing.assert_allclose(big_face.points, 1.2 * face.points, atol=1e-7)
    _, rig0 = load_face_and_rig(None)
    assert big_rig.fapu.ES == pytest.approx(1.2 * rig0.fapu.ES, rel=1e-9)
    # a calibration can start from another rig: --face
    again = tmp_path / "again.json"
    assert fba("face", "calibrate", str(fp), str(again), "--face", str(out)) == 0
    f2, _ = load_face_and_rig(again)
    np.testing.assert_allclose(f2.points, big_face.points, rtol=0, atol=1e-9)  # its own points: nothing changes


def test_import_writes_a_rig_and_reports_snapping(face, tmp_path, capsys):
    mesh = face.to_polydata()
    mesh.points = np.asarray(mesh.points) * [1.1, 1.0, 1.0]
    path = tmp_path / "head.ply"
    mesh.save(path)
    fp = tmp_path / "head.fp"
    fp.write_text("".join(f"{k} vertex {v}\n" for k, v in face.feature_points.items()))
    out = tmp_path / "head.json"
    assert fba("face", "import", str(path), str(fp), str(out)) == 0
    text = capsys.readouterr().out
    assert f"imported {path}: {face.n_vertices} vertices" in text and "lips:" in text
    f, rig = load_face_and_rig(out)
    assert f.n_vertices == face.n_vertices and rig.n_vertices == face.n_vertices
    assert rig.fapu.MW == pytest.approx(1.1 * load_face_and_rig(None)[1].fapu.MW, rel=1e-6)


def test_import_errors_are_one_line_naming_the_place(face, tmp_path, capsys):
    mesh = face.to_polydata()
    path = tmp_path / "head.ply"
    mesh.save(path)
    fp = tmp_path / "few.txt"
    fp.write_text("3.1 vertex 0\n3.3 vertex 1\n")
    assert fba("face", "import", str(path), str(fp), str(tmp_path / "x.json")) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0
    assert "missing feature points for FAPU: ES needs 3.5, 3.6" in err and "head.ply" in err
    assert not (tmp_path / "x.json").exists()

    bad = tmp_path / "bad.txt"
    bad.write_text("3.5 1 2\n")
    assert fba("face", "calibrate", str(bad), str(tmp_path / "y.json")) == 1
    assert f"{bad}:1: point 3.5: expected" in capsys.readouterr().err


def test_import_of_a_wfm_with_its_own_mapping_needs_no_feature_file(face, tmp_path, capsys):
    lines = ["# VERTEX LIST:", str(face.n_vertices)] + [f"{x:.5f} {y:.5f} {z:.5f}" for x, y, z in face.points]
    lines += ["# FACE LIST:", str(len(face.triangles))] + [f"{a} {b} {c}" for a, b, c in face.triangles]
    lines += ["# FEATURE POINTS:", str(len(face.feature_points))]
    lines += [f"{v} {k}" for k, v in face.feature_points.items()] + ["# END OF FILE"]
    wfm = tmp_path / "candide_like.wfm"
    wfm.write_text("\n".join(lines) + "\n")
    out = tmp_path / "c.json"
    assert fba("face", "import", str(wfm), "-", str(out)) == 0
    f, rig = load_face_and_rig(out)
    assert f.feature_points == face.feature_points and rig.n_vertices == face.n_vertices
    # without the mapping and without a feature file there is nothing to go by: a one-line error
    bare = tmp_path / "bare.wfm"
    bare.write_text("\n".join(lines[: lines.index("# FEATURE POINTS:")]) + "\n")
    assert fba("face", "import", str(bare), "-", str(tmp_path / "d.json")) == 1
    assert "bare.wfm: no feature points" in capsys.readouterr().err


def test_render_takes_a_calibrated_rig(face, tmp_path):
    import imageio.v3 as iio

    fp = tmp_path / "wide.txt"
    assert fba("face", "features", str(fp), "--scale", "1.3", "1.0", "1.0") == 0
    rig = tmp_path / "wide.json"
    assert fba("face", "calibrate", str(fp), str(rig)) == 0
    a, b = tmp_path / "default.png", tmp_path / "wide.png"
    assert fba("render", "--pose", "joy", "--size", "96x120", str(a)) == 0
    assert fba("render", "--pose", "joy", "--size", "96x120", "--face", str(rig), str(b)) == 0
    ia, ib = iio.imread(a), iio.imread(b)
    assert ia.shape[:2] == ib.shape[:2] == (120, 96)
    assert np.abs(ia.astype(int) - ib.astype(int)).mean() > 1.0  # a different face, not the default again
