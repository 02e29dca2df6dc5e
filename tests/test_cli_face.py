"""`fba face info`, `fba pose`, `fba render` through the real entry point."""

from __future__ import annotations

import json

import numpy as np
import pytest

from codec.fapfile import write_fap
from codec.faps import fap
from codec.sequence import FapSequence
from muscles.cli.main import main
from muscles.faces.mesh import save_face
from muscles.faces.synthetic import synthetic_face
from muscles.rig_build import build_rig
from muscles.rig_file import save_rig


@pytest.fixture(scope="module")
def synth_rig(tmp_path_factory):
    """A rig file pointing at the synthetic face saved beside it (small and fast)."""
    d = tmp_path_factory.mktemp("synth")
    face = synthetic_face()
    save_face(face, d / "synth.face.npz")
    save_rig(build_rig(face, face_ref="synth.face.npz"), d / "synth.json")
    return d / "synth.json"


def test_face_info_text_and_json(capsys, synth_rig):
    assert main(["face", "info", "--face", str(synth_rig)]) == 0
    out = capsys.readouterr().out
    assert "synthetic" in out and "FAPU0 (mm): ES0 60.00" in out
    assert "11.5   missing: no hair on the synthetic face" in out
    assert "unsupported FAPs: none" in out
    assert main(["face", "info", "--json", "--face", str(synth_rig)]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["vertices"] == synthetic_face().n_vertices
    assert rep["feature_points"]["7.1"]["virtual"] is True
    assert rep["fapu0_mm"]["MW"] == pytest.approx(55.0)
    assert {m["name"] for m in rep["muscles"]} >= {"jaw", "mouth_upper", "eyelid_upper_l", "brow_l_inner"}


def test_face_info_reports_unsupported_faps_with_reasons(capsys, tmp_path):
    face = synthetic_face()
    del face.feature_points["10.1"]
    face.missing["10.1"] = "no ear top on this test face"
    save_face(face, tmp_path / "f.npz")
    assert main(["face", "info", "--json", "--face", str(tmp_path / "f.npz")]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["unsupported_faps"]["65"]["name"] == "raise_l_ear"
    assert "10.1" in rep["unsupported_faps"]["65"]["reason"]
    assert rep["feature_points"]["10.1"]["missing"] == "no ear top on this test face"


def test_default_face_info_runs(capsys):
    assert main(["face", "info"]) == 0
    assert "muscles:" in capsys.readouterr().out


def _read_ply_points(path) -> np.ndarray:
    raw = path.read_bytes()
    head, body = raw.split(b"end_header\n", 1)
    n = int(next(line for line in head.decode().splitlines() if line.startswith("element vertex")).split()[-1])
    v = np.frombuffer(body[: n * 15], dtype=np.dtype([("p", "<f4", 3), ("c", "u1", 3)]))
    return v["p"].astype(float)


def test_pose_writes_the_deformed_mesh_in_vertex_order(tmp_path, synth_rig, capsys):
    from muscles.deform import Deformer

    face = synthetic_face()
    d = Deformer(face, build_rig(face))
    out = tmp_path / "p.ply"
    assert main(["pose", "--fap", "open_jaw=400", "--fap", "19=300", str(out), "--face", str(synth_rig)]) == 0
    v = np.zeros(68)
    v[fap("open_jaw").index], v[18] = 400, 300
    assert np.allclose(_read_ply_points(out), d.deform(v), atol=1e-4)
    neutral = tmp_path / "n.obj"
    assert main(["pose", str(neutral), "--face", str(synth_rig)]) == 0
    lines = neutral.read_text().splitlines()
    pts = np.array([[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("v ")])
    assert np.allclose(pts, face.points, atol=1e-5)
    assert sum(ln.startswith("f ") for ln in lines) == len(face.triangles)


def test_pose_with_viseme_and_expression_and_vtp(tmp_path, synth_rig):
    import pyvista as pv

    from muscles.deform import Deformer
    from muscles.resolve import resolve_pose

    out = tmp_path / "p.vtp"
    assert main(["pose", "--viseme", "aa,PP,40", "--expression", "joy,63,surprise,20", str(out),
                 "--face", str(synth_rig)]) == 0  # fmt: skip
    face = synthetic_face()
    want = Deformer(face, build_rig(face)).deform(resolve_pose(viseme=(10, 1, 40), expression=(1, 63, 6, 20)))
    assert np.allclose(pv.read(out).points, want, atol=1e-4)


@pytest.mark.parametrize(
    "argv, message, code",
    [
        (["pose", "--fap", "open_mouth=3", "x.ply"], "no FAP named 'open_mouth'", 2),
        (["pose", "--fap", "open_jaw", "x.ply"], "expected NAME=VALUE", 2),
        (["pose", "--fap", "open_jaw=nan", "x.ply"], "not a finite number", 2),
        (["pose", "--viseme", "aa,0", "x.ply"], "expected S1,S2,BLEND", 2),
        (["pose", "--viseme", "aa,0,x", "x.ply"], "blend 'x' is not a whole number", 2),
        (["pose", "--viseme", "zz,0,3", "x.ply"], "viseme 'zz'", 2),
        (["pose", "--expression", "joy,99", "x.ply"], "intensities 0..63", 2),
        (["pose", "--expression", "joy,lots", "x.ply"], "intensity 'lots' is not a whole number", 2),
        (["pose", "x.stl"], "written as .ply, .obj, .vtp", 2),
        (["pose", "nowhere/x.ply"], "folder nowhere does not exist", 1),
        (["render", "--pose", "happy", "x.png"], "not a pose name", 2),
        (["render", "--pose", "joy", "x.jpg"], "written as .png", 2),
        (["render", "--pose", "joy", "nowhere/x.png"], "folder nowhere does not exist", 1),
        (["render", "only_one_path"], "takes IN", 2),
        (["render", "--size", "641x480", "a.fap", "b.mp4"], "even number", 2),
        (["render", "a.fap", "b.avi"], "unknown output type '.avi'; fba render writes OUT.mp4", 2),
        (["face", "info", "--face", "/nonexistent/rig.json"], "no such rig file", 1),
    ],
)
def test_user_errors_are_one_line_messages(argv, message, code, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == code
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_render_pose_and_sheet(tmp_path, synth_rig, capsys):
    import imageio.v3 as iio

    out = tmp_path / "joy.png"
    assert main(["render", "--pose", "joy", str(out), "--size", "96x128", "--face", str(synth_rig)]) == 0
    assert iio.imread(out).shape[:2] == (128, 96)
    sheet = tmp_path / "sheet.png"
    assert main(["render", "--pose", "neutral,joy,aa", "--columns", "2", str(sheet), "--size", "96x128",
                 "--face", str(synth_rig)]) == 0  # fmt: skip
    img = iio.imread(sheet)
    assert img.shape[:2] == (256, 192)
    assert not np.array_equal(img[:128, :96], img[:128, 96:])  # neutral and joy differ


def test_render_stream_to_mp4_with_progress(tmp_path, synth_rig, capsys):
    seq = FapSequence.empty(4, fps=12)
    k = fap("open_jaw").index
    seq.mask[:, k] = True
    seq.values[:, k] = [0, 300, 600, 900]
    src = tmp_path / "s.fap"
    write_fap(seq, src)
    out = tmp_path / "s.mp4"
    assert main(["render", str(src), str(out), "--size", "96x128", "--face", str(synth_rig)]) == 0
    cap = capsys.readouterr()
    assert "4/4" in cap.err and "wrote" in cap.out
    import imageio.v2 as iio2

    with iio2.get_reader(out) as rd:
        assert sum(1 for _ in rd) == 4


def test_render_an_fba_bitstream(tmp_path, synth_rig, capsys):
    pytest.importorskip("codec.bitstream")
    seq = FapSequence.empty(3, fps=10)
    k = fap("open_jaw").index
    seq.mask[:, k] = True
    seq.values[:, k] = [0, 400, 800]
    src = tmp_path / "s.fap"
    write_fap(seq, src)
    fba = tmp_path / "s.fba"
    assert main(["encode", str(src), str(fba)]) == 0
    out = tmp_path / "frames"
    assert main(["render", str(fba), str(out), "--size", "64x80", "--face", str(synth_rig)]) == 0
    assert len(list(out.glob("frame_*.png"))) == 3


def test_render_photo_hands_over_to_the_photo_renderer(tmp_path, monkeypatch):
    import muscles.cli.photo

    calls = []
    monkeypatch.setattr(muscles.cli.photo, "render_cli", lambda a: calls.append((a.photo, a.pose, a.output)) or 0)
    out = tmp_path / "p.png"
    assert main(["render", "--photo", "face.json", "--pose", "joy", str(out)]) == 0
    assert calls == [("face.json", "joy", str(out))]


def test_render_warns_about_faps_the_face_cannot_show(tmp_path, capsys):
    face = synthetic_face()
    del face.feature_points["9.3"]
    face.missing["9.3"] = "no nose tip on this test face"
    save_face(face, tmp_path / "f.npz")
    seq = FapSequence.empty(2, fps=10)
    k = fap("raise_nose").index
    seq.mask[:, k] = True
    seq.values[:, k] = [0, 300]
    src = tmp_path / "s.fap"
    write_fap(seq, src)
    assert main(["render", str(src), str(tmp_path / "out"), "--size", "64x80", "--face", str(tmp_path / "f.npz")]) == 0
    err = capsys.readouterr().err
    assert "FAP 63 raise_nose" in err and "9.3" in err
