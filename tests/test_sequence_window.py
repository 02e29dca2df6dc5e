"""The sequence part plugged into the real main window: open .fap/.fba (menu seam, drag-and-drop),
save as .fap and as a bitstream, the sequence in the project file, undo of timeline edits."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QMimeData, QPointF, QSettings, Qt, QUrl  # noqa: E402
from PySide6.QtGui import QDragEnterEvent, QDropEvent  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from codec.fapfile import read_fap  # noqa: E402
from codec.faps import QP, fap  # noqa: E402
from editor.sequence.stream_model import have_bitstream  # noqa: E402
from tests.test_editor_support import sphere_face  # noqa: E402

pytestmark = pytest.mark.gui
JAW = fap("open_jaw").index
needs_bitstream = pytest.mark.skipif(not have_bitstream(), reason="codec.bitstream (CODEC engineer) not available yet")


def make_window(qtbot, tmp_path, monkeypatch):
    """A shown main window on the small face, its recovery folder and settings inside tmp_path."""
    monkeypatch.setenv("FBA_STUDIO_RECOVERY_DIR", str(tmp_path / "recovery"))
    from editor.scene import Scene
    from editor.window import MainWindow

    w = MainWindow(Scene(sphere_face(20)), settings=QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    w.prompt_unsaved = False
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    return w


@pytest.fixture
def window(qtbot, tmp_path, monkeypatch):
    return make_window(qtbot, tmp_path, monkeypatch)


@pytest.fixture
def fixture_fap(xface_dir):
    return xface_dir / "joy.fap"


def test_install_adds_docks_menu_actions_and_openers(window):
    s = window.sequence
    assert s.timeline_dock.isVisible() and s.stream_dock.isVisible()
    texts = [a.text() for a in window.menus["File"].actions()]
    for t in ("Open &sequence (.fap, .fba)…", "Save sequence as .&fap…", "Save sequence as &bitstream (.fba)…",
              "&Export video / PNG frames…"):
        assert t in texts
    assert texts.index("&Export video / PNG frames…") < texts.index("&Quit")
    assert window.file_openers[".fap"] == s.open_sequence and ".fba" in window.file_openers


def test_open_fap_shows_its_frames_in_the_pose(window, fixture_fap):
    seq = read_fap(fixture_fap)
    assert window.open_file(str(fixture_fap))
    doc = window.sequence.doc
    assert doc.length == len(seq) and doc.fps == float(seq.fps)
    window.sequence.timeline.frame_spin.setValue(40)
    held = seq.held()
    assert np.array_equal(window.pose.values[2:], held.values[40, 2:])
    tl = window.sequence.timeline
    assert tl.length_spin.value() == 108 and tl.fps_spin.value() == 25 and "/ 107" in tl.count_label.text()


def test_save_as_fap_round_trips(window, fixture_fap, tmp_path):
    window.open_file(str(fixture_fap))
    out = tmp_path / "out.fap"
    assert window.sequence.save_fap(out)
    assert read_fap(out).equals(read_fap(fixture_fap))


def test_drag_and_drop_opens_a_sequence(window, fixture_fap, qtbot):
    md = QMimeData()
    md.setUrls([QUrl.fromLocalFile(str(fixture_fap))])
    pos = QPointF(200, 200)
    enter = QDragEnterEvent(pos, Qt.DropAction.CopyAction, md, Qt.MouseButton.LeftButton,
                            Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(window, enter)
    assert enter.isAccepted()
    drop = QDropEvent(pos, Qt.DropAction.CopyAction, md, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(window, drop)
    qtbot.waitUntil(lambda: window.sequence.doc.source == str(fixture_fap), timeout=10000)
    assert window.sequence.doc.length == 108


def test_drop_of_an_unknown_file_is_refused(window, tmp_path):
    p = tmp_path / "notes.txt"
    p.write_text("hello")
    md = QMimeData()
    md.setUrls([QUrl.fromLocalFile(str(p))])
    enter = QDragEnterEvent(QPointF(10, 10), Qt.DropAction.CopyAction, md, Qt.MouseButton.LeftButton,
                            Qt.KeyboardModifier.NoModifier)
    enter.ignore()
    QApplication.sendEvent(window, enter)
    assert not enter.isAccepted()


def test_a_broken_fap_file_reports_file_and_line(window, tmp_path, monkeypatch):
    bad = tmp_path / "bad.fap"
    bad.write_text("2.1 x 25 1\n0 0 1\n")
    errors = []
    monkeypatch.setattr(window, "error", errors.append)
    assert not window.open_file(str(bad))
    assert errors and f"{bad}:2" in errors[0]


def test_timeline_edits_are_undoable_and_saved_in_the_project(window, tmp_path, monkeypatch):
    import editor.window
    from editor.scene import Scene

    monkeypatch.setattr(editor.window, "load_scene", lambda *a: Scene(sphere_face(20)))
    tl = window.sequence.timeline
    window.edit("fap:3", 300)
    tl.record_key()
    tl.frame_spin.setValue(10)
    window.edit("fap:3", 700)
    tl.record_key()
    assert window.is_modified()
    tl.frame_spin.setValue(5)
    assert window.pose.values[JAW] == 500
    proj = tmp_path / "p.fbaproj"
    assert window.save_project_to(proj)
    window.undo_stack.undo()  # the second key
    assert window.sequence.doc.track.frames == [0]
    assert window.open_project(str(proj))
    assert window.sequence.doc.track.frames == [0, 10]
    assert window.sequence.doc.frame(5)[0][JAW] == 500
    assert not window.is_modified()
    # File > Save (the window's own save) writes the sequence as it is now
    tl.frame_spin.setValue(20)
    window.edit("fap:3", 100)
    tl.record_key()
    assert window.save_project()
    import json

    saved = json.loads(proj.read_text())["extras"]["sequence"]["track"]["keys"]
    assert [k["frame"] for k in saved] == [0, 10, 20]


@needs_bitstream
def test_fap_to_fba_and_back_within_the_quantiser_bound(window, fixture_fap, tmp_path):
    from editor.sequence.stream_model import EncodeOptions

    seq = read_fap(fixture_fap)
    window.open_file(str(fixture_fap))
    out = tmp_path / "joy.fba"
    quant = 4
    preview = window.sequence.save_bitstream(out, EncodeOptions(quant=quant))
    assert preview is not None and out.stat().st_size == preview.n_bytes
    assert window.open_file(str(out))
    doc = window.sequence.doc
    assert doc.length == len(seq) and doc.fps == float(seq.fps)
    back = doc.sequence().held().values
    ref = seq.held().values
    active = seq.mask.any(axis=0)
    active[:2] = False
    err = np.abs(back - ref)[:, active]
    assert np.all(err <= (QP * quant / 2)[active] + 1e-9)
    assert preview.max_error == err.max()
    assert window.sequence.stream_panel.summary is not None
    assert window.sequence.stream_panel.summary.frames == len(seq)


APP_DRIVER = """
import json, sys
from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication
import editor.app, editor.scene, editor.window
from editor.window import application
from tests.test_editor_support import sphere_face

editor.window.load_scene = lambda *a: editor.scene.Scene(sphere_face(20))  # the small face, for speed

def look():
    from editor.window import MainWindow
    w = [w for w in QApplication.topLevelWidgets() if isinstance(w, MainWindow)][0]
    print("STATE " + json.dumps({"source": w.sequence.doc.source, "length": w.sequence.doc.length}), flush=True)
    w.prompt_unsaved = False
    w.close()
    QApplication.instance().quit()

application([sys.argv[0]])  # before any timer: main() reuses it
QTimer.singleShot(100, look)
sys.exit(editor.app.main(sys.argv[1:]))
"""


def test_fba_studio_file_opens_the_sequence(tmp_path, fixture_fap):
    """`fba-studio FILE.fap` (editor.app.main, in its own process) opens the sequence in the new window."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = dict(os.environ, PYTHONPATH=str(root), FBA_STUDIO_RECOVERY_DIR=str(tmp_path / "recovery"),
               XDG_CONFIG_HOME=str(tmp_path / "config"))
    r = subprocess.run([sys.executable, "-c", APP_DRIVER, str(fixture_fap)], env=env, cwd=tmp_path,
                       capture_output=True, text=True, timeout=120)
    states = [ln for ln in r.stdout.splitlines() if ln.startswith("STATE ")]
    assert states, r.stderr[-3000:]
    assert json.loads(states[0][6:]) == {"source": str(fixture_fap), "length": 108}


def test_unsaved_changes_prompt_before_opening_a_sequence(window, fixture_fap, monkeypatch):
    from PySide6.QtWidgets import QMessageBox

    window.prompt_unsaved = True
    window.edit("fap:3", 100)
    window.sequence.timeline.record_key()
    asked = []

    def cancel(*args, **kw):
        asked.append(args[2] if len(args) > 2 else "")
        return QMessageBox.StandardButton.Cancel

    monkeypatch.setattr(QMessageBox, "question", cancel)
    assert not window.sequence.open_dropped(str(fixture_fap))
    assert asked and "unsaved changes" in asked[0]
    assert window.sequence.doc.track.frames == [0]  # nothing replaced
    monkeypatch.setattr(QMessageBox, "question", lambda *a, **k: QMessageBox.StandardButton.Discard)
    assert window.sequence.open_dropped(str(fixture_fap))
    assert window.sequence.doc.length == 108
    window.prompt_unsaved = False


def test_window_autosaves_unsaved_work_and_forgets_it_once_saved(window, tmp_path):
    s = window.sequence
    assert not s.autosaver.save_now() and not s.store.path.exists()  # nothing unsaved: nothing written
    window.edit("fap:3", 250)
    s.timeline.record_key()
    assert s.autosaver.save_now()
    from editor.sequence.autosave import RecoveryStore

    r = RecoveryStore.read(s.store.path)
    assert r.project["extras"]["sequence"]["track"]["keys"][0]["faps"]["3"] == 250
    assert r.project["pose"]["faps"]["open_jaw"] == 250
    window.save_project_to(tmp_path / "p.fbaproj")
    assert not s.store.path.exists()  # saved: the recovery file goes
    window.edit("fap:3", 260)
    assert s.autosaver.save_now()
    window.close()
    QApplication.processEvents()
    assert not s.store.path.exists()  # a clean close leaves no recovery file


@needs_bitstream
def test_save_as_bitstream_from_the_menu(window, fixture_fap, tmp_path, monkeypatch):
    from PySide6.QtWidgets import QDialog, QFileDialog

    from editor.sequence.stream_save import SaveBitstreamDialog

    window.open_file(str(fixture_fap))
    out = tmp_path / "menu.fba"
    shown = {}

    def run_dialog(dlg):
        dlg.quant.setValue(4)  # the user picks fap_quant 4, reads the preview, presses Save
        shown["text"] = dlg.result.text()
        shown["preview"] = dlg.preview
        return QDialog.DialogCode.Accepted

    monkeypatch.setattr(SaveBitstreamDialog, "exec", run_dialog)
    monkeypatch.setattr(QFileDialog, "getSaveFileName", lambda *a, **k: (str(out), ""))
    window.sequence.actions["save_bitstream"].trigger()
    assert out.read_bytes() == shown["preview"].data
    assert f"{shown['preview'].n_bytes} bytes" in shown["text"]
    assert window.sequence.stream_panel.summary.quant == "4"
    assert "menu.fba" in window.sequence.stream_panel.info.text()


def test_play_in_the_window_shows_the_frames_due_by_the_clock(window, fixture_fap):
    clock = {"t": 50.0}
    tl = window.sequence.timeline
    tl.now = lambda: clock["t"]  # the timeline's injectable clock: no sleeps
    window.open_file(str(fixture_fap))
    held = read_fap(fixture_fap).held()
    window.sequence.actions["play"].trigger()
    assert tl.playing
    for _ in range(20):  # 20 ticks of 20 ms: 0.4 s = 10 frames at 25 fps
        clock["t"] += 0.02
        tl.timer.timeout.emit()
    assert window.sequence.doc.playhead == 10
    assert np.array_equal(window.pose.values[2:], held.values[10, 2:])
    window.sequence.actions["play"].trigger()
    assert not tl.playing and "played 11 frames" in tl.status_label.text()


def test_recovery_is_offered_at_start_and_recover_brings_the_work_back(qtbot, tmp_path, monkeypatch):
    import os
    import subprocess
    import sys

    from PySide6.QtWidgets import QMessageBox

    from editor.sequence.autosave import RecoveryStore
    from editor.sequence.model import SequenceDocument
    from muscles.keyframes import KeyTrack

    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    track = KeyTrack(30)
    v = np.zeros(68, np.int64)
    v[JAW] = 444
    track.record(7, v)
    doc = SequenceDocument(track)
    project = {"format": "fba-studio-project", "version": 1, "face": None, "rig": None, "library": None,
               "pose": {"faps": {"open_jaw": 444}}, "extras": {"sequence": doc.to_dict()}}
    RecoveryStore(tmp_path / "recovery", pid=p.pid).write(project, str(tmp_path / "lost.fbaproj"))
    monkeypatch.delenv("FBA_STUDIO_RECOVER", raising=False)
    import editor.scene
    from editor.scene import Scene

    monkeypatch.setattr(editor.scene, "load_scene", lambda *a: Scene(sphere_face(20)))
    w = make_window(qtbot, tmp_path, monkeypatch)
    qtbot.waitUntil(lambda: getattr(w.sequence, "recovery_box", None) is not None, timeout=10000)
    box = w.sequence.recovery_box
    assert "did not close cleanly" in box.text() and "lost.fbaproj" in box.text()
    box.button(QMessageBox.StandardButton.Yes).click()
    qtbot.waitUntil(lambda: w.sequence.doc.track.frames == [7], timeout=10000)
    assert w.pose.values[JAW] == 444 and w.is_modified()
    assert str(w.project.path) == str(tmp_path / "lost.fbaproj")
    assert [f.name for f in (tmp_path / "recovery").iterdir()] == [f"autosave-{os.getpid()}.json"]


def test_the_window_with_the_sequence_docks_fits_1280_by_800(window, fixture_fap):
    """Regression: a long status message and tall minimum sizes once forced the window to 1582x838."""
    window.open_file(str(fixture_fap))
    window.sequence.timeline._status("dropped 1234 frames to keep 25 fps (rendering is slower) " * 3)
    hint = window.minimumSizeHint()
    assert hint.width() <= 1280 and hint.height() <= 800
