"""The timeline widget driven through its real widgets (pytest-qt, Xvfb)."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPoint, QPointF, Qt
from PySide6.QtGui import QMouseEvent, QUndoStack
from PySide6.QtWidgets import QApplication

from codec.faps import fap
from editor.sequence.model import SequenceDocument
from editor.sequence.timeline import TimelineWidget
from muscles.keyframes import KeyTrack

pytestmark = pytest.mark.gui
JAW = fap("open_jaw").index


class FakeClock:
    def __init__(self) -> None:
        self.t = 1000.0

    def __call__(self) -> float:
        return self.t


class Rig:
    """The window's side of the seam: a pose to record from and a place frames are shown."""

    def __init__(self) -> None:
        self.values = np.zeros(68, np.int64)
        self.shown: list[np.ndarray] = []

    def source(self):
        return self.values.copy(), np.zeros(4, np.int64), np.zeros(6, np.int64)

    def sink(self, values, vis, expr) -> None:
        self.shown.append(values.copy())


@pytest.fixture
def tl(qtbot):
    doc = SequenceDocument(KeyTrack(25, fps=25))
    stack = QUndoStack()
    rig = Rig()
    clock = FakeClock()
    w = TimelineWidget(doc, stack, rig.source, rig.sink, now=clock)
    qtbot.addWidget(w)
    w.resize(1000, 420)
    w.show()
    qtbot.waitExposed(w)
    return w, doc, stack, rig, clock


def test_record_keys_at_0_and_10_gives_interpolated_pose_at_5(tl, qtbot):
    w, doc, stack, rig, _ = tl
    rig.values[JAW] = 0
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.frame_spin.setValue(10)
    rig.values[JAW] = 600
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    assert doc.track.frames == [0, 10]
    w.frame_spin.setValue(5)
    assert doc.playhead == 5
    assert rig.shown[-1][JAW] == 300
    # undo removes the second key through the window's stack
    stack.undo()
    assert doc.track.frames == [0]
    stack.redo()
    assert doc.track.frames == [0, 10]


def test_interpolation_choice_applies_to_the_selected_key(tl, qtbot):
    w, doc, stack, rig, _ = tl
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.frame_spin.setValue(10)
    rig.values[JAW] = 1000
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    doc.select_keys([0])
    w.interp_combo.setCurrentIndex(1)
    w.interp_combo.activated.emit(1)
    assert doc.track[0].interp == "smooth"
    assert doc.frame(2)[0][JAW] < 200
    stack.undo()
    assert doc.track[0].interp == "linear"


def test_every_frame_mode_shows_each_frame_and_says_so(tl, qtbot):
    w, doc, _, rig, clock = tl
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.every_frame = True
    qtbot.mouseClick(w.play_button, Qt.MouseButton.LeftButton)
    for _ in range(5):
        clock.t += 0.2  # rendering takes 5 frame periods: no frame is dropped, the animation runs slower
        w.timer.timeout.emit()
    assert doc.playhead == 5 and w.clock.dropped == 0
    assert w.clock.achieved_fps() == pytest.approx(6 / 1.0)
    w.set_playing(False)
    assert "every frame" in w.status_label.text() and "dropped" not in w.status_label.text()


def test_play_advances_the_playhead_at_the_frame_rate(tl, qtbot):
    w, doc, _, rig, clock = tl
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    qtbot.mouseClick(w.play_button, Qt.MouseButton.LeftButton)
    assert w.playing
    for _ in range(12):  # 12 ticks of 20 ms = 0.24 s = 6 frames at 25 fps
        clock.t += 0.02
        w.timer.timeout.emit()
    assert doc.playhead == 6 and len(rig.shown) >= 7  # every frame reached the face
    assert w.frame_spin.value() == 0  # the counter is redrawn a few times a second only, while playing
    clock.t += 0.02
    w.timer.timeout.emit()
    assert w.frame_spin.value() == 6  # 0.26 s after the start
    # a slow frame: the playhead jumps with the clock, and the status says frames were dropped
    clock.t += 0.2
    w.timer.timeout.emit()
    assert doc.playhead == 11
    assert "dropped 4 frames" in w.status_label.text()
    assert "showing" in w.status_label.text() and "of 25" in w.status_label.text()  # the rate really shown
    # reaching the end stops playback (no loop)
    clock.t += 1.0
    w.timer.timeout.emit()
    assert doc.playhead == 24 and not w.playing and w.play_button.text() == "Play"


def _send(widget, kind, pos: QPoint, buttons) -> None:
    button = Qt.MouseButton.LeftButton if kind != QEvent.Type.MouseMove else Qt.MouseButton.NoButton
    ev = QMouseEvent(kind, QPointF(pos), QPointF(widget.mapToGlobal(pos)), button, buttons,
                     Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, ev)


def _drag(qtbot, plot, start_data: tuple[float, float], end_data: tuple[float, float]) -> None:
    vb = plot.getPlotItem().getViewBox()

    def to_widget(x, y) -> QPoint:
        scene = vb.mapViewToScene(QPointF(x, y))
        return plot.mapFromScene(scene)

    vp = plot.viewport()
    a, b = to_widget(*start_data), to_widget(*end_data)
    left = Qt.MouseButton.LeftButton
    _send(vp, QEvent.Type.MouseButtonPress, a, left)
    for k in range(1, 6):
        p = a + (b - a) * (k / 5)
        _send(vp, QEvent.Type.MouseMove, p, left)
        qtbot.wait(5)
    _send(vp, QEvent.Type.MouseButtonRelease, b, Qt.MouseButton.NoButton)


def test_dragging_a_curve_point_edits_the_key_in_one_undo_step(tl, qtbot):
    w, doc, stack, rig, _ = tl
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.frame_spin.setValue(10)
    rig.values[JAW] = 400
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.fap_list.item(0).setSelected(True)  # FAP 3 open_jaw
    assert doc.selected_faps == [3]
    w.curves_plot.setYRange(-1000, 1000, padding=0)
    w.curves_plot.setXRange(0, 24, padding=0)
    qtbot.wait(20)
    before = stack.count()
    _drag(qtbot, w.curves_plot, (10, 400), (10, 700))
    assert stack.count() == before + 1  # the whole drag merged into one step
    assert abs(doc.track[10].values[JAW] - 700) <= 20  # a pixel's worth of FAPU
    assert abs(doc.frame(5)[0][JAW] - doc.track[10].values[JAW] / 2) <= 1
    stack.undo()
    assert doc.track[10].values[JAW] == 400


def test_select_several_keys_and_shift_them(tl, qtbot):
    w, doc, stack, rig, _ = tl
    for f in (0, 5, 10):
        w.frame_spin.setValue(f)
        rig.values[JAW] = 10 * f
        qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    doc.select_keys([5, 10])
    qtbot.mouseClick(w.right_button, Qt.MouseButton.LeftButton)
    qtbot.mouseClick(w.right_button, Qt.MouseButton.LeftButton)
    assert doc.track.frames == [0, 7, 12]
    # a shift that would land on a key is refused with a message, nothing moves
    doc.select_keys([7])
    for _ in range(5):
        qtbot.mouseClick(w.right_button, Qt.MouseButton.LeftButton)
    assert doc.track.frames == [0, 11, 12]
    assert "land on the key at frame 12" in w.status_label.text()
    stack.undo()
    assert doc.track.frames == [0, 10, 12]
    qtbot.mouseClick(w.delete_button, Qt.MouseButton.LeftButton)
    assert doc.track.frames == [0, 12]


def test_drag_on_the_key_strip_moves_the_key(tl, qtbot):
    w, doc, stack, rig, _ = tl
    for f in (0, 8):
        w.frame_spin.setValue(f)
        qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.keys_plot.setXRange(0, 24, padding=0)
    qtbot.wait(20)
    _drag(qtbot, w.keys_plot, (8, 0), (14, 0))
    assert doc.track.frames == [0, 14]
    stack.undo()
    assert doc.track.frames == [0, 8]


def test_curve_drag_with_auto_ranged_axes_lands_where_the_mouse_is(tl, qtbot):
    """The axes would re-fit to the changing curve during a drag; they hold still until it ends."""
    w, doc, stack, rig, _ = tl
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.frame_spin.setValue(10)
    rig.values[JAW] = 400
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    doc.select_faps([3])
    qtbot.wait(20)
    vb = w.curves_plot.getPlotItem().getViewBox()
    assert vb.autoRangeEnabled()[1]  # y follows the data
    lo, hi = vb.viewRange()[1]
    target = lo + 0.25 * (hi - lo)
    _drag(qtbot, w.curves_plot, (10, 400), (10, target))
    span = hi - lo
    assert abs(doc.track[10].values[JAW] - target) <= 0.02 * span


def test_length_of_the_animation_is_an_undoable_edit(tl, qtbot):
    w, doc, stack, rig, _ = tl
    w.frame_spin.setValue(20)
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.length_spin.setValue(200)
    assert doc.length == 200 and w.frame_spin.maximum() == 199
    stack.undo()
    assert doc.length == 25 and w.length_spin.value() == 25
    w.length_spin.setValue(10)  # shorter than the key at frame 20: refused, the box shows the length again
    assert doc.length == 25 and w.length_spin.value() == 25
    assert "last key at frame 20" in w.status_label.text()


def test_an_edit_keeps_the_users_zoom(tl, qtbot):
    w, doc, stack, rig, _ = tl
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.keys_plot.setXRange(5, 12, padding=0)
    w.frame_spin.setValue(8)
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    lo, hi = w.keys_plot.getPlotItem().getViewBox().viewRange()[0]
    assert (round(lo), round(hi)) == (5, 12)
    w.length_spin.setValue(60)  # a new length frames the whole animation again
    lo, hi = w.keys_plot.getPlotItem().getViewBox().viewRange()[0]
    assert lo <= 0 and hi >= 59


def test_key_strip_and_curves_line_up_frame_by_frame(tl, qtbot):
    w, doc, *_ = tl
    doc.select_faps([3])
    qtbot.wait(30)

    def screen_x(plot, frame):
        vb = plot.getPlotItem().getViewBox()
        return plot.mapToGlobal(plot.mapFromScene(vb.mapViewToScene(QPointF(frame, 0)))).x()

    for f in (0, 10, 24):
        assert abs(screen_x(w.keys_plot, f) - screen_x(w.curves_plot, f)) <= 1
    vb = w.curves_plot.getPlotItem().getViewBox()
    assert vb.viewRange()[0][0] <= 0  # frame 0 is in view, not under the axis


def test_clicking_the_plot_background_moves_the_playhead(tl, qtbot):
    w, doc, *_ = tl
    w.curves_plot.setXRange(0, 24, padding=0)
    qtbot.wait(20)
    vb = w.curves_plot.getPlotItem().getViewBox()
    y = sum(vb.viewRange()[1]) / 2
    pos = w.curves_plot.mapFromScene(vb.mapViewToScene(QPointF(17, y)))
    qtbot.mouseClick(w.curves_plot.viewport(), Qt.MouseButton.LeftButton, pos=pos)
    assert doc.playhead == 17 and w.frame_spin.value() == 17


def test_frame_rate_is_an_undoable_edit_and_playback_follows_it(tl, qtbot):
    w, doc, stack, rig, clock = tl
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    w.fps_spin.setValue(29.97)
    assert doc.track.fps == Fraction(2997, 100)
    w.fps_spin.setValue(10)
    qtbot.mouseClick(w.play_button, Qt.MouseButton.LeftButton)
    clock.t += 0.55
    w.timer.timeout.emit()
    assert doc.playhead == 5  # 0.55 s at 10 fps
    w.set_playing(False)
    stack.undo()
    assert abs(doc.fps - 29.97) < 1e-9 and abs(w.fps_spin.value() - 29.97) < 1e-9


def test_when_frames_drop_the_face_comes_first_and_the_counter_catches_up(tl, qtbot):
    w, doc, stack, rig, clock = tl
    qtbot.mouseClick(w.record_button, Qt.MouseButton.LeftButton)
    qtbot.mouseClick(w.play_button, Qt.MouseButton.LeftButton)
    clock.t += 0.2  # a slow frame: 4 dropped
    w.timer.timeout.emit()
    assert doc.playhead == 5 and w.frame_spin.value() == 5
    shown = len(rig.shown)
    clock.t += 0.08  # the next frames come 80 ms apart: each is shown, the counter only every 100 ms
    w.timer.timeout.emit()
    assert doc.playhead == 7 and len(rig.shown) == shown + 1
    assert w.frame_spin.value() == 5  # not redrawn yet
    clock.t += 0.08
    w.timer.timeout.emit()
    assert doc.playhead == 9 and w.frame_spin.value() == 9
    clock.t += 0.04
    w.timer.timeout.emit()
    assert doc.playhead == 10 and w.frame_spin.value() == 9
    qtbot.mouseClick(w.play_button, Qt.MouseButton.LeftButton)  # pause: the counter shows the frame
    assert w.frame_spin.value() == 10 and w.keys_playhead.value() == 10
