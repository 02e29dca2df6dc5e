"""The editor's File ▸ Get the realistic head (ICT-FaceKit, MIT)…: opening it, remembering it, offline (Xvfb)."""

from __future__ import annotations

import dataclasses

import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QSettings  # noqa: E402

from tests import test_editor_support as support  # noqa: E402
from tests.test_ict import KIT_DIR, OBJ, UNREACHABLE  # noqa: E402

default_scene, window = support.default_scene, support.window
needs_kit = pytest.mark.skipif(not OBJ.is_file(), reason=f"ICT-FaceKit fixtures not found at {KIT_DIR}")


def _no_error(text: str) -> None:
    raise AssertionError(f"the window reported an error: {text}")  # a dialog would wait for ever


@needs_kit
def test_get_the_head_opens_it_remembers_it_and_the_next_window_opens_on_it(window, qtbot, monkeypatch, tmp_path):
    from editor import realistic_head
    from editor.window import MainWindow

    monkeypatch.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(window, "error", _no_error)
    act = window.actions["get_realistic_head"]
    assert act.text() == realistic_head.ACTION_TEXT and act in window.menus["File"].actions()
    act.trigger()
    qtbot.waitUntil(lambda: window.face.n_vertices == 26719, timeout=30000)
    assert window.project.face == "ict-facekit"
    assert window.settings.value(realistic_head.STARTUP_KEY) == "ict-facekit"
    window.settings.sync()
    again = MainWindow(settings=QSettings(window.settings.fileName(), QSettings.Format.IniFormat))
    again.prompt_unsaved = False
    qtbot.addWidget(again)
    assert again.face.n_vertices == 26719


@needs_kit
def test_a_project_on_the_head_keeps_its_name(window, qtbot, monkeypatch, tmp_path):
    from editor.project import load_project

    monkeypatch.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(window, "error", _no_error)
    assert window.open_face("ict-facekit")
    (tmp_path / "sub").mkdir()
    assert window.save_project_to(tmp_path / "sub" / "p.fbaproj")
    assert load_project(tmp_path / "sub" / "p.fbaproj").face == "ict-facekit"


def test_offline_without_the_files_is_a_clear_message_and_the_face_stays(window, qtbot, monkeypatch, tmp_path):
    from editor import realistic_head
    from muscles.faces import fetch

    monkeypatch.delenv("FBA_STUDIO_DATA", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    kit = dataclasses.replace(fetch.ICT, base_url=UNREACHABLE, urls={"LICENSE": UNREACHABLE + "LICENSE"})
    monkeypatch.setitem(fetch.KITS, "ict-facekit", kit)
    seen: list[str] = []
    monkeypatch.setattr(window, "error", seen.append)
    n = window.face.n_vertices
    worker = realistic_head.get_realistic_head(window, wait=True)
    assert worker is not None
    qtbot.waitUntil(lambda: bool(seen), timeout=30000)
    assert "generic_neutral_mesh.obj is missing and cannot be downloaded" in seen[0] and "\n" not in seen[0]
    assert window.face.n_vertices == n
    assert window.settings.value(realistic_head.STARTUP_KEY, "") == ""


def test_cancel_stops_the_download(window, qtbot, monkeypatch, tmp_path):
    """A download that would go on for ever (a fake downloader) stops when Cancel is pressed."""
    from editor import realistic_head
    from muscles.faces import fetch

    monkeypatch.delenv("FBA_STUDIO_DATA", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))

    def endless(name, progress, cancelled):
        def download(url, output_file, pooch_obj):
            done = 0
            while True:  # the progress callback raises once Cancel is asked for
                done += 1024
                progress(name, done, 0)
                if cancelled():
                    raise fetch._Cancelled

        return download

    monkeypatch.setattr(fetch, "_downloader", endless)
    seen: list[str] = []
    monkeypatch.setattr(window, "error", seen.append)
    worker = realistic_head.get_realistic_head(window)
    qtbot.wait(200)
    from PySide6.QtWidgets import QProgressDialog

    # shown at once, though the size is unknown (a dialog never given a value would show only after 4 s)
    (dialog,) = [d for d in window.findChildren(QProgressDialog) if d.isVisible()]
    assert "Downloading" in dialog.labelText() and "of ? KiB" in dialog.labelText()
    worker.cancel_requested = True
    qtbot.waitUntil(lambda: bool(seen), timeout=30000)
    assert "cancelled" in seen[0]
    assert not list((tmp_path / "cache").rglob("generic_neutral_mesh.obj"))
