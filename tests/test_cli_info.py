"""`fba info` and the command line's error behaviour."""

import subprocess
import sys

from muscles.cli.main import main


def test_info_on_joy_fixture(xface_dir, capsys):
    assert main(["info", str(xface_dir / "joy.fap")]) == 0
    out = capsys.readouterr().out
    assert "frames:     108" in out
    assert "frame rate: 25 fps" in out
    assert "duration:   4.320 s" in out
    assert "group  2 (jaw, chin, inner lowerlip, cornerlips, midlip): 16/16" in out
    assert "open_jaw" in out and "MNS" in out


def test_info_on_bundled_sample(capsys):
    from tests.conftest import ROOT

    assert main(["info", str(ROOT / "assets" / "samples" / "talking.fap")]) == 0
    out = capsys.readouterr().out
    assert "frames:     72" in out and "viseme" in out


def test_user_errors_go_to_stderr_without_traceback(tmp_path):
    bad = tmp_path / "bad.fap"
    bad.write_text("2.1 x 25 1\n0 1 0\n")
    for args in (["info", str(bad)], ["info", str(tmp_path / "missing.fap")]):
        r = subprocess.run([sys.executable, "-m", "muscles.cli", *args], capture_output=True, text=True)
        assert r.returncode == 1
        assert r.stdout == ""
        assert "Traceback" not in r.stderr
        assert r.stderr.startswith("fba info: error:")
    r = subprocess.run([sys.executable, "-m", "muscles.cli", "info", str(bad)], capture_output=True, text=True)
    assert f"{bad}:2:" in r.stderr and "68 mask bits" in r.stderr


def test_help_works():
    r = subprocess.run([sys.executable, "-m", "muscles.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "info" in r.stdout
