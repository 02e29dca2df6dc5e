"""Autosave and crash recovery: the recovery store, the autosaver, the window's use of them, and the
kill-and-restart test (a real editor process, SIGKILLed after an autosave, then started again)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from editor.sequence.autosave import Autosaver, RecoveryError, RecoveryStore

ROOT = Path(__file__).resolve().parents[1]


def dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_store_round_trip_and_orphans(tmp_path):
    gone = dead_pid()
    old = RecoveryStore(tmp_path, pid=gone)
    old.write({"format": "fba-studio-project", "version": 1}, "/x/p.fbaproj")
    live = RecoveryStore(tmp_path, pid=os.getpid())
    live.write({"a": 1}, None)
    orphans, problems = RecoveryStore(tmp_path, pid=os.getpid()).orphans()
    assert [r.pid for r in orphans] == [gone] and not problems
    assert orphans[0].project_path == "/x/p.fbaproj" and orphans[0].project["version"] == 1
    (tmp_path / "autosave-12.json").write_text("{not json")
    _, problems = live.orphans()
    assert problems and "autosave-12.json:1:2: not valid JSON" in problems[0]
    with pytest.raises(RecoveryError, match="unsupported recovery version 7"):
        p = tmp_path / "v.json"
        p.write_text(json.dumps({"format": "fba-studio-recovery", "version": 7}))
        RecoveryStore.read(p)


def test_autosaver_writes_only_changes_and_clears_when_nothing_is_unsaved(qtbot, tmp_path):
    state = {"snap": ({"v": 1}, None)}
    store = RecoveryStore(tmp_path)
    a = Autosaver(store, lambda: state["snap"], interval=0.05)
    assert a.save_now() and store.path.exists()
    assert not a.save_now()  # unchanged: no rewrite
    state["snap"] = ({"v": 2}, None)
    a.start()
    qtbot.waitUntil(lambda: a.writes == 2, timeout=10000)
    assert RecoveryStore.read(store.path).project == {"v": 2}
    state["snap"] = None  # saved: nothing unsaved any more
    qtbot.waitUntil(lambda: not store.path.exists(), timeout=10000)
    a.stop()


def test_autosave_env_interval_is_validated(monkeypatch):
    from editor.sequence.autosave import autosave_interval

    monkeypatch.setenv("FBA_STUDIO_AUTOSAVE_SECONDS", "0.5")
    assert autosave_interval() == 0.5
    monkeypatch.setenv("FBA_STUDIO_AUTOSAVE_SECONDS", "soon")
    with pytest.raises(RecoveryError, match="expected a number of seconds"):
        autosave_interval()


# ------------------------------------------------------------------------ the kill-and-restart test
DRIVER = textwrap.dedent(
    """
    import json, os, sys
    from pathlib import Path
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication
    import editor.app
    import editor.scene
    import editor.window

    from tests.test_editor_support import sphere_face

    def small_scene(face_path=None, rig_path=None, library_path=None):
        # the test's small face stands in for the default head (faster, and independent of it)
        return editor.scene.Scene(sphere_face(20))

    editor.window.load_scene = editor.scene.load_scene = small_scene
    phase = sys.argv[1]
    args = sys.argv[2:]

    def window():
        from editor.window import MainWindow
        ws = [w for w in QApplication.topLevelWidgets() if isinstance(w, MainWindow)]
        return ws[0] if ws and hasattr(ws[0], "sequence") else None

    def edit():
        w = window()
        if w is None:
            QTimer.singleShot(50, edit)
            return
        tl = w.sequence.timeline
        w.edit("fap:3", 300)
        tl.record_key()
        tl.frame_spin.setValue(10)
        w.edit("fap:3", 700)
        w.edit("fap:31", -120)
        tl.record_key()
        tl.frame_spin.setValue(5)
        wait_for_autosave()

    def wait_for_autosave():
        w = window()
        path = w.sequence.store.path
        if path.exists() and w.sequence.autosaver.writes:
            print("AUTOSAVED", path, flush=True)
            return
        QTimer.singleShot(50, wait_for_autosave)

    tries = [0]

    def report():
        w = window()
        tries[0] += 1
        if (w is None or not w.sequence.doc.track.frames) and tries[0] < 200:
            QTimer.singleShot(50, report)  # recovery runs once the event loop starts
            return
        doc = w.sequence.doc
        out = {
            "frames": doc.track.frames,
            "jaw_at_5": int(doc.frame(5)[0][2]),
            "brow_at_10": int(doc.frame(10)[0][30]),
            "pose_jaw": int(w.pose.values[2]),
            "modified": w.is_modified(),
            "project": str(w.project.path),
            "face": w.project.face,
        }
        print("STATE " + json.dumps(out), flush=True)
        w.prompt_unsaved = False
        w.close()
        QApplication.instance().quit()

    editor.window.application([sys.argv[0]])  # before any timer: main() reuses it
    QTimer.singleShot(0, edit if phase == "edit" else report)
    sys.exit(editor.app.main(args))
    """
)


@pytest.mark.gui
def test_kill_and_restart_recovers_the_edits(tmp_path):
    pytest.importorskip("pyvistaqt")
    from editor.project import Project

    proj = tmp_path / "work.fbaproj"
    Project().save(proj)
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    env = dict(os.environ)
    env.update({
        "FBA_STUDIO_RECOVERY_DIR": str(tmp_path / "recovery"),
        "FBA_STUDIO_AUTOSAVE_SECONDS": "0.3",
        "XDG_CONFIG_HOME": str(tmp_path / "config"),  # the window's QSettings, away from the user's
        "PYTHONPATH": str(ROOT),
    })
    first = subprocess.Popen([sys.executable, str(driver), "edit", str(proj)], env=env, cwd=tmp_path,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        line = ""
        while time.monotonic() < deadline:
            line = first.stdout.readline()
            if line.startswith("AUTOSAVED") or not line:
                break
        assert line.startswith("AUTOSAVED"), first.stderr.read() if first.poll() is not None else "no autosave"
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait(10)
    assert first.returncode == -signal.SIGKILL
    leftovers = list((tmp_path / "recovery").glob("autosave-*.json"))
    assert len(leftovers) == 1  # the crash left its recovery file

    env["FBA_STUDIO_RECOVER"] = "yes"
    second = subprocess.run([sys.executable, str(driver), "report"], env=env, cwd=tmp_path,
                            capture_output=True, text=True, timeout=90)
    states = [ln for ln in second.stdout.splitlines() if ln.startswith("STATE ")]
    assert states, second.stderr[-3000:]
    state = json.loads(states[0][6:])
    assert state["frames"] == [0, 10]
    assert state["jaw_at_5"] == 500 and state["brow_at_10"] == -120
    assert state["pose_jaw"] == 500  # the playhead was at frame 5
    assert state["modified"] is True  # recovered work is unsaved work
    assert state["project"] == str(proj)
    # the recovered process took the work over: the crashed process's file is gone; a clean exit left none
    assert not list((tmp_path / "recovery").glob("autosave-*.json"))


def test_the_tests_recover_nothing_of_a_users(tmp_path):
    """A recovery file in the user's folder (a crashed editor's) must not reach the tests' windows."""
    import os

    from editor.sequence.autosave import recovery_dir

    assert recovery_dir() == Path(os.environ["FBA_STUDIO_RECOVERY_DIR"])
    assert "fba-studio-test-recovery-" in str(recovery_dir())
