"""The conventions every `fba` command keeps: --version, -q/-v/--debug anywhere, `-` for stdin/stdout, exit
codes, Ctrl-C and SIGTERM leaving no temporary files, outputs checked before any work, no writing over an
input, no X11 warning when rendering without a display, the bundled samples."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from muscles.cli.main import main
from tests.conftest import ROOT

SAMPLE = ROOT / "assets" / "samples" / "talking.fap"


def fba_process(*args: str, cwd: Path | None = None, env: dict | None = None, **kw) -> subprocess.CompletedProcess:
    e = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.run([sys.executable, "-m", "muscles.cli", *args], capture_output=True, cwd=cwd, env=e, **kw)


def test_version_comes_from_the_package_metadata(capsys):
    import tomllib

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert re.fullmatch(rf"fba {re.escape(version)}( \(not installed: a checkout\))?\n", capsys.readouterr().out)


@pytest.mark.parametrize("argv", [["-q", "info", str(SAMPLE)], ["info", "-q", str(SAMPLE)],
                                  ["info", str(SAMPLE), "--debug", "-v"], ["--debug", "samples", "-q"]])
def test_common_options_anywhere_on_every_subcommand(argv, capsys):
    assert main(argv) == 0


def test_every_subcommand_takes_q_v_debug():
    from muscles.cli.face import register as register_face
    from muscles.cli.main import _subparsers, build_parser
    from muscles.cli.samples import register as register_samples

    parsers = list(_subparsers(build_parser([register_face, register_samples])))
    assert len(parsers) >= 10
    for p in parsers:
        opts = {s for a in p._actions for s in a.option_strings}
        assert {"-q", "-v", "--debug"} <= opts, p.prog


def test_debug_after_the_subcommand_shows_the_traceback(tmp_path):
    r = fba_process("info", str(tmp_path / "missing.fap"), "--debug", text=True)
    assert r.returncode == 1 and "Traceback" in r.stderr
    r = fba_process("info", str(tmp_path / "missing.fap"), text=True)
    assert r.returncode == 1 and "Traceback" not in r.stderr and r.stderr.count("\n") == 1


def test_quiet_silences_status_lines_not_results(tmp_path, capsys):
    assert main(["encode", str(SAMPLE), str(tmp_path / "a.fba")]) == 0
    assert "bits/frame" in capsys.readouterr().out
    assert main(["encode", "-q", str(SAMPLE), str(tmp_path / "b.fba")]) == 0
    assert capsys.readouterr().out == ""
    assert main(["-q", "info", str(tmp_path / "b.fba")]) == 0
    assert "frames:" in capsys.readouterr().out


def test_dash_is_stdin_and_stdout_for_fap_and_fba():
    enc = fba_process("encode", "-", "-", input=SAMPLE.read_bytes())
    assert enc.returncode == 0 and enc.stdout[:4] == b"\x00\x00\x01\xba"
    assert b"bits/frame" in enc.stderr  # the status line moves to stderr when stdout carries the data
    dec = fba_process("decode", "-", "-", input=enc.stdout)
    assert dec.returncode == 0 and dec.stdout.startswith(b"2.1 ")
    info = fba_process("info", "-", input=dec.stdout, text=False)
    assert info.returncode == 0 and b"frames:     72" in info.stdout
    info = fba_process("info", "-", input=enc.stdout)
    assert info.returncode == 0 and b"FBA bitstream" in info.stdout and b"<stdin>" in info.stdout


def test_usage_errors_exit_2_and_failures_exit_1(tmp_path):
    assert fba_process("info").returncode == 2  # argparse: missing argument
    assert fba_process("nosuchcommand").returncode == 2
    assert fba_process("render", "--pose", "joy", str(tmp_path / "x.gif")).returncode == 2
    assert fba_process("info", str(tmp_path / "missing.fap")).returncode == 1


def test_an_output_that_is_the_input_is_refused(tmp_path, capsys):
    same = tmp_path / "same.fap"
    same.write_bytes(SAMPLE.read_bytes())
    before = same.read_bytes()
    assert main(["encode", str(same), str(same)]) == 1
    assert main(["decode", str(same), str(tmp_path / "." / "same.fap")]) == 1
    assert "is also the input" in capsys.readouterr().err
    assert same.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["same.fap"]


def test_outputs_are_checked_before_any_work(tmp_path, monkeypatch, capsys):
    import muscles.cli.calibrate as calibrate
    import muscles.cli.face as face

    def no_work(*a, **k):
        raise AssertionError("the face was loaded before the output was checked")

    import muscles.cli.photo as photo

    monkeypatch.setattr(face, "_load", no_work)
    monkeypatch.setattr(calibrate, "_load_base", no_work)
    monkeypatch.setattr(photo, "photo_scene", no_work)
    photo_face = str(ROOT / "assets" / "photo" / "astronaut.json")
    assert main(["render", "--photo", photo_face, "--pose", "joy", str(tmp_path / "missing" / "x.png")]) == 1
    assert main(["render", "--photo", photo_face, str(SAMPLE), str(tmp_path / "missing" / "x.mp4")]) == 1
    assert main(["render", "--pose", "joy", str(tmp_path / "missing" / "x.png")]) == 1
    assert main(["render", str(SAMPLE), str(tmp_path / "missing" / "x.mp4")]) == 1
    assert main(["pose", str(tmp_path / "missing" / "x.ply")]) == 1
    feats = tmp_path / "f.txt"
    feats.write_text("3.5 1 2 3\n")
    assert main(["face", "calibrate", str(feats), str(tmp_path)]) == 2  # a folder is not a rig file
    assert main(["face", "calibrate", str(feats), str(feats)]) == 2
    err = capsys.readouterr().err
    assert "folder" in err and "a rig is written as .json" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]  # nothing written, not even the face beside it


def test_errors_name_no_temporary_file_and_no_raw_python_message(tmp_path, capsys):
    assert main(["pose", "--viseme", "aa,0,x", str(tmp_path / "p.ply")]) == 2
    assert main(["pose", "--expression", "joy,a", str(tmp_path / "p.ply")]) == 2
    err = capsys.readouterr().err
    assert "invalid literal" not in err and ".tmp" not in err and err.count("\n") == 2


def test_render_keeps_the_users_files_in_the_output_folder(tmp_path, capsys):
    src = tmp_path / "short.fap"
    lines = SAMPLE.read_text().splitlines()
    header = lines[0].split()
    src.write_text(" ".join(header[:-1] + ["2"]) + "\n" + "\n".join(lines[1:5]) + "\n")
    out = tmp_path / "frames"
    out.mkdir()
    (out / "mine.txt").write_text("keep")
    assert main(["render", str(src), str(out), "--size", "64x80"]) == 1
    assert "not empty" in capsys.readouterr().err and sorted(os.listdir(out)) == ["mine.txt"]
    assert main(["render", str(src), str(out), "--size", "64x80", "--overwrite", "-q"]) == 0
    assert sorted(os.listdir(out)) == ["frame_00000.png", "frame_00001.png", "mine.txt"]
    assert (out / "mine.txt").read_text() == "keep"
    assert capsys.readouterr().err == ""  # -q: no progress bar


def test_ctrl_c_exits_130_and_removes_temporary_files(tmp_path, monkeypatch, capsys):
    import muscles.render as render

    real = render.FaceRenderer.render
    calls = {"n": 0}

    def interrupted(self, points=None):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(self, points)

    monkeypatch.setattr(render.FaceRenderer, "render", interrupted)
    for out in ("clip.mp4", "frames"):
        calls["n"] = 0
        assert main(["render", str(SAMPLE), str(tmp_path / out), "--size", "64x80", "-q"]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


SLOW_RENDER = """
import sys, time
import muscles.render as render
real = render.FaceRenderer.render
def slow(self, points=None):
    time.sleep(0.1)  # a render long enough to be stopped in the middle
    return real(self, points)
render.FaceRenderer.render = slow
from muscles.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


def test_sigterm_removes_the_temporary_frame_folder(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen([sys.executable, "-c", SLOW_RENDER, "render", str(SAMPLE), str(tmp_path / "frames"),
                          "--size", "64x80"], stderr=subprocess.PIPE, env=env, cwd=tmp_path)  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not any(f.name.endswith(".png") for d in tmp_path.glob(".frames.*") for f in d.iterdir()):
            assert time.monotonic() < deadline and p.poll() is None, "the render did not start"
            time.sleep(0.02)
        p.send_signal(signal.SIGTERM)
        assert p.wait(timeout=60) == 143
    finally:
        p.kill()
        p.wait()
    assert b"Traceback" not in p.stderr.read()
    assert list(tmp_path.iterdir()) == []


def test_rendering_without_a_display_prints_no_x11_warning(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "VTK_DEFAULT_OPENGL_WINDOW")}
    env["PYTHONPATH"] = str(ROOT)
    r = subprocess.run([sys.executable, "-m", "muscles.cli", "render", "--pose", "joy", "--size", "64x80", "-q",
                        str(tmp_path / "j.png")], capture_output=True, env=env, text=True)  # fmt: skip
    assert r.returncode == 0 and r.stderr == "" and r.stdout == ""
    import imageio.v3 as iio

    img = iio.imread(tmp_path / "j.png")
    assert img.shape[:2] == (80, 64) and np.ptp(img) > 50  # a face, not a blank


def test_samples_are_listed_and_copied_out(tmp_path, capsys):
    assert main(["samples"]) == 0
    out = capsys.readouterr().out
    assert "talking.fap" in out and "72 frames" in out
    assert main(["samples", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["astronaut.json", "blinks_head.fap", "expressions.fap",
                                                          "talking.fap"]  # fmt: skip
    assert (tmp_path / "talking.fap").read_bytes() == SAMPLE.read_bytes()
    (tmp_path / "talking.fap").write_text("mine")
    assert main(["samples", str(tmp_path)]) == 1  # not over the user's file
    assert (tmp_path / "talking.fap").read_text() == "mine"
    assert main(["info", str(tmp_path / "expressions.fap")]) == 0


def test_verbose_says_which_face_and_how_long(tmp_path, capsys):
    assert main(["pose", "-v", str(tmp_path / "n.obj")]) == 0
    err = capsys.readouterr().err
    assert re.search(r"face 'default': \d+ vertices, \d+ muscles", err) and re.search(r"fba pose: [\d.]+ s", err)
    assert main(["pose", str(tmp_path / "m.obj")]) == 0
    assert capsys.readouterr().err == ""


def test_a_write_failure_names_the_output_not_a_temporary_file(tmp_path, capsys, monkeypatch):
    import codec.atomic

    def full(*a, **k):
        raise OSError(28, "No space left on device", str(tmp_path / ".x.fba.abc123.tmp"))

    monkeypatch.setattr(codec.atomic.tempfile, "mkstemp", full)
    assert main(["encode", str(SAMPLE), str(tmp_path / "x.fba")]) == 1
    err = capsys.readouterr().err
    assert f"{tmp_path / 'x.fba'}: No space left on device" in err and ".tmp" not in err


@pytest.mark.parametrize("name", ["p.vtp", "p.ply"])
def test_pose_meshes_get_the_users_normal_mode(tmp_path, name):
    import stat

    old = os.umask(0o022)
    try:
        assert main(["pose", "-q", str(tmp_path / name)]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644  # mkstemp's 0600 before
    assert [p.name for p in tmp_path.iterdir()] == [name]


def test_an_interrupted_rig_write_leaves_no_face_file_without_its_rig(tmp_path, monkeypatch):
    import muscles.rig_file
    from muscles.cli.calibrate import write_rig_and_face
    from muscles.faces.synthetic import synthetic_face

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(muscles.rig_file, "save_rig", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_rig_and_face(tmp_path / "r.json", synthetic_face())
    assert list(tmp_path.iterdir()) == []
