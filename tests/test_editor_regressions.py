"""Bugs a new user hit in the real window (issue 14), each driven the way the user met it."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QEvent, QPoint, QPointF, Qt  # noqa: E402
from PySide6.QtGui import QMouseEvent, QUndoStack  # noqa: E402
from PySide6.QtWidgets import QApplication  # noqa: E402

from codec.faps import fap  # noqa: E402
from tests.test_editor_support import default_scene  # noqa: E402,F401,F811 (a fixture)
from tests.test_sequence_window import make_window  # noqa: E402

pytestmark = pytest.mark.gui
JAW = fap("open_jaw").index


@pytest.fixture
def window(qtbot, tmp_path, monkeypatch):
    return make_window(qtbot, tmp_path, monkeypatch)


def test_ctrl_l_and_the_menu_turn_mirroring_on(window, qtbot):
    act = window.actions["mirror"]
    act.trigger()  # what Edit > Link left/right and Ctrl+L do
    assert act.isChecked() and window.fap_panel.mirror_box.isChecked() and window.pose.mirror
    window.edit("fap:31", 200)  # raise_l_i_eyebrow: its twin follows
    assert window.pose.values[fap("raise_r_i_eyebrow").index] == 200
    act.trigger()
    assert not window.pose.mirror and not window.fap_panel.mirror_box.isChecked()


def test_a_merged_drag_is_labelled_with_its_last_value(window):
    window.drags.start("fap:3")
    for v in (10, 120, 340):
        window.edit("fap:3", v)
    window.drags.stop("fap:3")
    assert window.undo_stack.count() == 1
    assert window.undo_stack.text(0) == "set open_jaw = 340"


def test_a_tuned_rig_survives_crash_recovery(qtbot, tmp_path, monkeypatch, default_scene):  # noqa: F811
    import copy

    from PySide6.QtCore import QSettings

    from editor.scene import Scene
    from editor.window import MainWindow

    monkeypatch.setenv("FBA_STUDIO_RECOVERY_DIR", str(tmp_path / "recovery"))
    monkeypatch.setattr("editor.window_files.QMessageBox.warning", lambda *a: pytest.fail(f"error dialog: {a[2]}"))
    scene = Scene(default_scene.face, copy.deepcopy(default_scene.rig), library=default_scene.library)
    scene.rebuild_deformer()
    window = MainWindow(scene, settings=QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    window.prompt_unsaved = False
    qtbot.addWidget(window)
    name = next(n for n in window.tuning.names() if window.rig.muscle(n).kind == "parallel")
    r0 = window.tuning.get(name, "radius")
    window.edit_muscle(f"muscle:{name}:radius", round(r0 * 1.5, 3))
    assert window.rig_modified
    s = window.sequence
    assert s.autosaver.save_now()
    data = json.loads(s.store.path.read_text())
    assert data["project"]["rig"] is not None  # the recovery refers to the tuned rig, not to no rig at all
    recovery = s.store.read(s.store.path)
    window.edit_muscle(f"muscle:{name}:radius", r0)  # the work "lost" in the crash
    assert s.recover(recovery)
    assert window.tuning.get(name, "radius") == pytest.approx(round(r0 * 1.5, 3))
    assert window.rig_modified and window.is_modified()
    assert window.project.rig is None  # saving the project writes the tuned rig beside it, as before the crash


def _send(widget, kind, pos: QPoint, buttons) -> None:
    button = Qt.MouseButton.LeftButton if kind != QEvent.Type.MouseMove else Qt.MouseButton.NoButton
    ev = QMouseEvent(kind, QPointF(pos), QPointF(widget.mapToGlobal(pos)), button, buttons,
                     Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, ev)


def test_a_key_under_the_playhead_drags_like_any_key(qtbot):
    """As a user does it: the mouse comes to rest over the key first (hover), then presses and drags."""
    from editor.sequence.model import SequenceDocument
    from editor.sequence.timeline import TimelineWidget
    from muscles.keyframes import KeyTrack

    doc = SequenceDocument(KeyTrack(25, fps=25))
    pose = np.zeros(68, np.int64)
    w = TimelineWidget(doc, QUndoStack(), lambda: (pose.copy(), np.zeros(4, np.int64), np.zeros(6, np.int64)),
                       lambda *_: None)
    qtbot.addWidget(w)
    w.resize(1000, 420)
    w.show()
    qtbot.waitExposed(w)
    w.record_key()
    w.frame_spin.setValue(8)
    w.record_key()  # the playhead stays on the new key
    w.keys_plot.setXRange(0, 24, padding=0)
    qtbot.wait(20)
    vb = w.keys_plot.getPlotItem().getViewBox()

    def at(frame):
        return w.keys_plot.mapFromScene(vb.mapViewToScene(QPointF(frame, 0)))

    vp = w.keys_plot.viewport()
    a, b = at(8), at(14)
    none, left = Qt.MouseButton.NoButton, Qt.MouseButton.LeftButton
    vp.setMouseTracking(True)  # as a real pointer: moves without a button reach the scene (hover)
    for k in range(3):
        _send(vp, QEvent.Type.MouseMove, a + QPoint(0, 2 - k), none)  # comes to rest on the key
        qtbot.wait(20)  # pyqtgraph drops moves closer together than its rate limit
    _send(vp, QEvent.Type.MouseButtonPress, a, left)
    for k in range(1, 6):
        _send(vp, QEvent.Type.MouseMove, a + (b - a) * (k / 5), left)
        qtbot.wait(20)
    _send(vp, QEvent.Type.MouseButtonRelease, b, none)
    assert doc.track.frames == [0, 14]


def test_opening_another_file_keeps_the_last_play_report(window, qtbot, xface_dir):
    tl = window.sequence.timeline
    window.open_file(str(xface_dir / "joy.fap"))
    clock = [100.0]
    tl.now = lambda: clock[0]
    tl.set_playing(True)
    for _ in range(25):
        clock[0] += 0.04
        tl._on_tick()
    tl.set_playing(False)
    report = tl.status_label.text()
    assert report.startswith("played") and " fps of 25" in report
    clock[0] += 100.0  # a while later the user opens another file
    window.open_file(str(xface_dir / "joy.fap"))
    assert tl.status_label.text() == report


def test_stream_info_plot_frames_each_new_stream(qtbot):
    from editor.sequence.stream_info import StreamInfoWidget
    from editor.sequence.stream_model import StreamSummary

    w = StreamInfoWidget()
    qtbot.addWidget(w)
    w.resize(400, 400)
    w.show()

    def summary(n, bits):
        return StreamSummary(frames=n, fps=25.0, mode="predictive", quant="1", i_planes=1, p_planes=n - 1,
                             skipped=0, n_bytes=n * bits // 8, kbps=1.0, bits_per_frame=np.full(n, bits),
                             intra=np.arange(n) == 0, group_kbps={}, other_kbps=0.0)

    vb = w.plot.getPlotItem().getViewBox()
    w.show_summary(summary(500, 4000), "big")
    qtbot.wait(20)
    vb.setRange(xRange=(100, 300), yRange=(0, 9000))  # the user zoomed into the first stream (wheel, drag)
    w.show_summary(summary(20, 40), "small")
    qtbot.wait(20)
    (x0, x1), (y0, y1) = vb.viewRange()
    assert -1 <= x0 and x1 < 30 and 40 <= y1 < 100  # the second stream's axes, not the first's


def test_picking_a_viseme_or_expression_at_weight_0_makes_it_visible(window):
    window.edit("expression:select1", 1)  # joy, intensity1 still 0
    assert window.pose.expression[1] == 63 and window.undo_stack.text(0) == "set expression select1 = 1 (intensity1 63)"
    window.edit("expression:intensity1", 20)
    window.edit("expression:select1", 2)  # the user's intensity stays
    assert window.pose.expression[1] == 20
    window.edit("expression:select2", 3)
    assert window.pose.expression[3] == 63
    window.edit("viseme:select1", 4)
    assert window.pose.viseme[2] == 63
    window.edit("viseme:select1", 0)  # picking none sets nothing
    assert window.pose.viseme[2] == 63
    window.undo_stack.undo()
    window.undo_stack.undo()
    assert window.pose.viseme[2] == 0  # the default came with the pick, in the same undo step


def test_a_damaged_stream_opens_with_its_good_frames(window, xface_dir, tmp_path):
    from codec.fapfile import read_fap
    from editor.sequence.stream_model import EncodeOptions, encode_preview

    joy = read_fap(xface_dir / "joy.fap")
    data = bytearray(encode_preview(joy, EncodeOptions(quant=2, intra_period=10, start_codes=True)).data)
    mid = len(data) // 2
    data[mid:mid + 6] = b"\xff\x00\xff\x13\x37\x00"
    (tmp_path / "bad.fba").write_bytes(bytes(data))
    assert window.open_file(tmp_path / "bad.fba")
    s = window.sequence
    assert s.damage and 10 <= s.doc.length and "frame(s) lost in 1 place(s)" in s.damage[0]
    assert "damaged" in window.statusBar().currentMessage() and "good frames" in window.statusBar().currentMessage()


def test_exported_video_gets_the_users_file_mode(window, tmp_path):
    import os

    from editor.sequence.export import export_sequence

    tl = window.sequence.timeline
    window.edit("fap:3", 0)
    tl.record_key()
    tl.frame_spin.setValue(3)
    window.edit("fap:3", 500)
    tl.record_key()
    window.sequence.doc.track.length = 4
    window.sequence.doc.touch()
    out = export_sequence(window, window.sequence.doc.sequence(), tmp_path / "a.mp4", "mp4", (64, 48))
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~umask


def test_save_dialog_says_dct_streams_need_fba_studio(qtbot, xface_dir):
    from codec.fapfile import read_fap
    from editor.sequence.stream_save import SaveBitstreamDialog

    dlg = SaveBitstreamDialog(read_fap(xface_dir / "joy.fap"))
    qtbot.addWidget(dlg)
    assert "only with FBA Studio" not in dlg.result.text()
    dlg.mode.setCurrentText("dct")
    assert "DCT-mode streams decode only with FBA Studio" in dlg.result.text()


def test_export_proposes_a_writable_place_the_faces_aspect_and_says_when_done(window, qtbot, tmp_path,
                                                                               monkeypatch):
    import os

    from editor.sequence.export import ExportDialog

    ro = tmp_path / "samples"  # a read-only folder of samples (root can write anywhere: the check is faked)
    ro.mkdir()
    real_access = os.access
    monkeypatch.setattr("editor.sequence.export.os.access",
                        lambda p, mode: False if str(p).startswith(str(ro)) else real_access(p, mode))
    window.sequence.doc.source = str(ro / "clip.fap")
    dlg = ExportDialog(window, window.sequence.doc)
    qtbot.addWidget(dlg)
    target = dlg.path_edit.text()
    assert not target.startswith(str(ro)) and target.endswith("clip.mp4")
    assert os.access(os.path.dirname(target), os.W_OK)
    pts = window.face.points
    aspect = np.ptp(pts[:, 0]) / np.ptp(pts[:, 1])
    assert dlg.width_box.value() / dlg.height_box.value() == pytest.approx(aspect, abs=0.01)
    tl = window.sequence.timeline
    tl.record_key()
    window.sequence.doc.track.length = 2
    window.sequence.doc.touch()
    dlg.width_box.setValue(64)
    dlg.height_box.setValue(48)
    dlg.path_edit.setText(str(tmp_path / "done.mp4"))
    dlg.export_button.click()
    assert dlg.result_path is not None and "exported 2 frames" in window.statusBar().currentMessage()


def test_a_fitted_negative_jaw_thrust_shows_in_its_row_and_survives_other_edits(window):
    """The fit poses thrust_jaw down to -600 (what a decoder accepts); the panel once clamped its row to the
    table's 0..600, so it showed 0 while the face was posed at -400, and typing there lost the value."""
    from editor.pose import PoseState

    n = fap("thrust_jaw").number
    state = window.pose.state()
    values = list(state.values)
    values[n - 1] = -400
    window.push_pose(PoseState(tuple(values), state.viseme, state.expression), "fit to jawOpen")
    row = window.fap_panel.rows[n]
    assert row.spin.value() == -400
    window.fap_panel.full_box.setChecked(True)
    assert row.slider.value() == -400
    window.edit("fap:3", 200)  # another FAP: the thrust stays
    assert window.pose.values[n - 1] == -400 and row.spin.value() == -400
    row.spin.setValue(-450)  # typed in its row
    assert window.pose.values[n - 1] == -450


def test_changing_the_slider_spans_keeps_each_rows_value_contribution_and_mark(window):
    """Rows skip a redraw when nothing they show changed; a new span (the "full" box) must still redraw
    them: it can clamp a slider and changes what lies beyond the fold-free range. It once also cleared the
    orange viseme/expression contribution beside each row."""
    panel = window.fap_panel
    n = fap("stretch_l_cornerlip").number
    row = panel.rows[n]
    values, contributions = np.zeros(68, np.int64), np.zeros(68, np.int64)
    values[n - 1], contributions[n - 1] = 1000, 190
    panel.full_box.setChecked(True)
    panel.show_pose(values, contributions)
    assert row.slider.value() == 1000 and row.contribution.text() == "+190"
    panel.set_spans({n: (-45, 31)})  # the fold-free span: the slider clamps, the value stays and is marked
    assert row.spin.value() == 1000 and row.contribution.text() == "+190"
    panel.full_box.setChecked(False)
    assert row.spin.property("beyond") and row.slider.value() == 31
    panel.full_box.setChecked(True)
    assert row.slider.value() == 1000 and row.contribution.text() == "+190"
