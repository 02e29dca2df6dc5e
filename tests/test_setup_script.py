"""tools/setup.sh and .ci/run: the set-up installs into a virtual environment of the checkout, never into the
(externally managed) system python, and CI runs exactly the README's test command."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import textwrap
from pathlib import Path

import pytest

from tests.conftest import ROOT

BASH = shutil.which("bash")
pytestmark = pytest.mark.skipif(BASH is None, reason="no bash here")


def readme_test_command() -> str:
    """The first command in a fenced block of the README that runs the tests (as the before-stop hook reads it)."""
    fenced = False
    for line in (ROOT / "README.md").read_text().splitlines():
        if line.strip().startswith("```"):
            fenced = not fenced
            continue
        if fenced and re.search(r"pytest|make test|\./test|tox|nox", line):
            return re.sub(r"^\s*(\$ )?", "", line)
    raise AssertionError("the README shows no test command")


def test_ci_runs_exactly_the_readmes_test_command_after_the_set_up():
    lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    cmd = readme_test_command()
    assert cmd == ".venv/bin/python -m pytest"
    assert cmd in lines and "bash tools/setup.sh" in lines
    assert lines.index("bash tools/setup.sh") < lines.index(cmd)


def _fake_checkout(tmp_path: Path) -> tuple[Path, Path]:
    """A copy of setup.sh in a checkout of its own, and a stand-in python that logs what it is asked to do
    (and makes a stand-in venv), so the script's logic runs without installing anything."""
    co = tmp_path / "checkout"
    (co / "tools").mkdir(parents=True)
    shutil.copy(ROOT / "tools" / "setup.sh", co / "tools" / "setup.sh")
    log = tmp_path / "calls.log"
    py = tmp_path / "python3"
    py.write_text(textwrap.dedent(f"""\
        #!{BASH}
        echo "$0 $*" >> {log}
        if [ "$1" = "-m" ] && [ "$2" = "venv" ]; then
          mkdir -p "$3/bin"; cp "$0" "$3/bin/python"; printf '#!{BASH}\\necho fba 9.9\\n' > "$3/bin/fba"
          chmod +x "$3/bin/fba"
        fi
        exit 0
        """))
    py.chmod(0o755)
    return co, py


def test_setup_installs_into_a_venv_in_the_checkout_not_into_the_system_python(tmp_path):
    co, py = _fake_checkout(tmp_path)
    env = {**os.environ, "PYTHON": str(py), "FBA_SKIP_APT": "1"}
    r = subprocess.run([BASH, str(co / "tools" / "setup.sh")], capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == 0, r.stderr
    calls = (tmp_path / "calls.log").read_text().splitlines()
    system = [c for c in calls if c.startswith(str(py))]
    venv = [c for c in calls if c.startswith(".venv/bin/python ")]
    assert any(c.endswith("-m venv .venv") for c in system)
    assert not any("pip" in c for c in system)  # nothing into the interpreter that made the venv
    assert any("-m pip install" in c and '-e .[dev]' in c for c in venv)
    assert "fba 9.9" in r.stdout and ".venv/bin/python -m pytest" in r.stdout
    assert not any("break-system-packages" in c for c in calls)


def test_setup_reuses_its_venv(tmp_path):
    co, py = _fake_checkout(tmp_path)
    env = {**os.environ, "PYTHON": str(py), "FBA_SKIP_APT": "1"}
    for _ in range(2):
        assert subprocess.run([BASH, str(co / "tools" / "setup.sh")], capture_output=True, env=env).returncode == 0
    calls = (tmp_path / "calls.log").read_text()
    assert calls.count("-m venv") == 1


def test_setup_refuses_a_python_older_than_3_11(tmp_path):
    co, _ = _fake_checkout(tmp_path)
    old = tmp_path / "python-old"
    old.write_text(f"#!{BASH}\n[ \"$1\" = -V ] && echo 'Python 3.9.2'\nexit 1\n")
    old.chmod(0o755)
    env = {**os.environ, "PYTHON": str(old), "FBA_SKIP_APT": "1"}
    r = subprocess.run([BASH, str(co / "tools" / "setup.sh")], capture_output=True, text=True, env=env)
    assert r.returncode == 1 and "needs Python >= 3.11" in r.stderr and "Python 3.9.2" in r.stderr
    assert not (co / ".venv").exists()
