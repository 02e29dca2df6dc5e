"""The package as users get it: declared dependencies, metadata, the sdist's contents, and the start-up check
that the imported top-level packages are FBA Studio's."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import tarfile
import tomllib
from pathlib import Path

import pytest

from tests.conftest import ROOT

PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
#: Import names whose distribution name differs from them.
DISTRIBUTION_OF = {"PIL": "pillow", "vtkmodules": "vtk", "PySide6": "pyside6-essentials", "skimage": "scikit-image",
                   "imageio_ffmpeg": "imageio-ffmpeg"}  # fmt: skip
OWN = {"codec", "muscles", "editor", "assets", "tests"}


def _requirement_names(reqs: list[str]) -> set[str]:
    import re

    return {re.split(r"[<>=!~\[; ]", r, maxsplit=1)[0].lower() for r in reqs}


def _third_party_imports() -> dict[str, str]:
    """Every top-level module imported by the shipped packages -> one file that imports it."""
    found: dict[str, str] = {}
    for pkg in ("codec", "muscles", "editor"):
        for f in (ROOT / pkg).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text())):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                for n in names:
                    top = n.split(".")[0]
                    if top not in sys.stdlib_module_names and top not in OWN and top != "__future__":
                        found.setdefault(top, str(f.relative_to(ROOT)))
    return found


def test_every_import_is_declared():
    declared = _requirement_names(PROJECT["dependencies"])
    extras = {k: _requirement_names(v) for k, v in PROJECT["optional-dependencies"].items()}
    optional = set().union(*extras.values())
    for top, where in _third_party_imports().items():
        dist = DISTRIBUTION_OF.get(top, top).lower()
        assert dist in declared or dist in optional, f"{where} imports {top}, which pyproject.toml does not declare"
    assert "pillow" in declared and "pooch" in declared


def test_qt_is_pyside6_essentials_not_the_meta_package():
    declared = _requirement_names(PROJECT["dependencies"])
    assert "pyside6-essentials" in declared and "pyside6" not in declared


def test_metadata_for_an_index():
    assert PROJECT["authors"] and PROJECT["license"] == "MIT"
    cls = PROJECT["classifiers"]
    assert any(c.startswith("Programming Language :: Python :: 3.11") for c in cls)
    assert any(c.startswith("Environment :: X11 Applications :: Qt") for c in cls)
    assert "version" in PROJECT and "dynamic" not in PROJECT  # the version is written once, here


def test_the_sdist_carries_what_its_tests_need(tmp_path):
    import setuptools

    if tuple(int(x) for x in setuptools.__version__.split(".")[:2]) < (77, 0):
        pytest.skip(f"setuptools {setuptools.__version__} cannot build this project (needs >= 77, the test extra)")
    build = f"from setuptools import build_meta as b; print(b.build_sdist({str(tmp_path)!r}))"
    r = subprocess.run([sys.executable, "-c", build], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    sdist = tmp_path / r.stdout.strip().splitlines()[-1]
    with tarfile.open(sdist) as t:
        names = {n.split("/", 1)[1] for n in t.getnames() if "/" in n}
    for need in ("tests/conftest.py", "tests/test_cli_conventions.py", "tools/setup.sh", "tools/make_samples.py",
                 "docs/img/editor_neutral.png", "assets/samples/talking.fap", "assets/faces/default/face.npz",
                 "LICENSE", "README.md", ".ci/run"):  # fmt: skip
        assert need in names, f"the sdist lacks {need}"
    assert not any("__pycache__" in n for n in names)


def _run_with(path_entries: list[Path], code: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(map(str, path_entries))}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=path_entries[0])


def test_start_up_names_a_foreign_package_of_the_same_name(tmp_path):
    other = tmp_path / "other"
    (other / "codec").mkdir(parents=True)
    (other / "codec" / "__init__.py").write_text("# PyPI's codec\n")
    ok = _run_with([ROOT], "from muscles.cli.provenance import problems; print(problems())")
    assert ok.returncode == 0 and ok.stdout.strip() == "[]", ok.stderr
    code = "import sys; from muscles.cli.provenance import problems; print('\\n'.join(problems()))"
    # a foreign 'codec' earlier on the path than FBA Studio's
    r = _run_with([other, ROOT], code)
    assert f"package 'codec' is imported from {other / 'codec'}" in r.stdout and "pipx install" in r.stdout


def test_start_up_names_a_package_whose_init_was_deleted(tmp_path):
    # the reported accident: installing and removing PyPI's `editor` took editor/__init__.py with it
    fake = tmp_path / "site"
    fake.mkdir()
    for name in ("codec", "muscles", "assets"):
        (fake / name).symlink_to(ROOT / name, target_is_directory=True)
    (fake / "editor").mkdir()
    for f in (ROOT / "editor").iterdir():
        if f.name != "__init__.py":
            (fake / "editor" / f.name).symlink_to(f, target_is_directory=f.is_dir())
    r = _run_with([fake], "from muscles.cli.main import main; raise SystemExit(main(['--version']))")
    assert r.returncode == 0 and "fba: warning: package 'editor'" in r.stderr and "has no __init__.py" in r.stderr
    r = _run_with([fake], "import editor.app; raise SystemExit(editor.app.main([]))")
    assert r.returncode == 1 and "fba-studio: error: package 'editor'" in r.stderr and "Traceback" not in r.stderr


def test_the_editor_without_a_display_says_so_instead_of_aborting():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    env["PYTHONPATH"] = str(ROOT)
    r = subprocess.run([sys.executable, "-m", "editor"], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 1 and "no display" in r.stderr and "xvfb-run" in r.stderr and "Traceback" not in r.stderr
