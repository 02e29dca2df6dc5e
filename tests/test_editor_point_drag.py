"""Dragging a feature point in the 3-D view sets the FAPs that move it (real mouse events on the view)."""

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QPoint, Qt  # noqa: E402

from codec.faps import fap, twin  # noqa: E402
from tests import test_editor_support as support  # noqa: E402

# the shared fixtures, by assignment (an import would be shadowed by the test parameters)
default_scene = support.default_scene
window = support.window


def _drag(qtbot, widget, start: QPoint, end: QPoint, steps: int = 4) -> None:
    qtbot.mousePress(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, start)
    for i in range(1, steps + 1):
        qtbot.mouseMove(widget, QPoint(start.x() + (end.x() - start.x()) * i // steps,
                                       start.y() + (end.y() - start.y()) * i // steps))
    qtbot.mouseRelease(widget, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, end)


def test_dragging_2_1_down_10_mm_opens_the_jaw_by_that_in_one_undo_step(window, qtbot):
    window.set_overlay("feature_points", True)
    plotter = window.viewport.plotter
    v = support.fp_vertex(window, "2.1")
    p0 = support.mesh_points(window)[v].copy()
    start = support._display(window, p0)
    below = support._display(window, p0 - np.array([0.0, 10.0, 0.0]))  # 10 mm down, on the screen
    cam = plotter.camera.position
    _drag(qtbot, plotter, start, QPoint(start.x(), below.y()))
    moved = support.mesh_points(window)[v] - p0
    assert window.pose.values[fap("open_jaw").index] > 0
    # the point follows the pointer: down by 10 mm (one pixel of rounding is about 0.2 mm here)
    assert np.linalg.norm(moved) == pytest.approx(10.0, rel=0.05)
    assert -moved[1] == pytest.approx(10.0, rel=0.05) and abs(moved[0]) < 0.5
    assert window.undo_stack.count() == 1 and plotter.camera.position == cam  # the camera did not turn
    assert window.selected_fp == "2.1"
    window.undo_stack.undo()
    assert np.allclose(support.mesh_points(window)[v], p0) and window.pose.values[fap("open_jaw").index] == 0


def test_a_drag_away_from_the_points_still_turns_the_camera(window, qtbot):
    window.set_overlay("feature_points", True)
    plotter = window.viewport.plotter
    cam = plotter.camera.position
    _drag(qtbot, plotter, QPoint(20, 20), QPoint(80, 60))
    assert plotter.camera.position != cam and window.undo_stack.count() == 0


def test_dragging_a_lip_corner_with_link_lr_moves_its_twin_too(window, qtbot):
    window.fap_panel.mirror_box.setChecked(True)
    window.set_overlay("feature_points", True)
    plotter = window.viewport.plotter
    v = support.fp_vertex(window, "2.4")  # the left inner lip corner: stretch_l_cornerlip, raise_l_cornerlip
    p0 = support.mesh_points(window)[v].copy()
    start = support._display(window, p0)
    up = support._display(window, p0 + np.array([0.0, 4.0, 0.0]))
    _drag(qtbot, plotter, start, QPoint(start.x(), up.y()))
    assert window.selected_fp == "2.4"
    raise_l = fap("raise_l_cornerlip")
    vals = window.pose.values
    assert vals[raise_l.index] > 0
    assert vals[twin(raise_l.number) - 1] == vals[raise_l.index]  # the right corner with it
    lo, hi = raise_l.min_value, raise_l.max_value
    assert all(lo <= vals[fap(n).index] <= hi for n in (12, 13, 6, 7))
    assert window.undo_stack.count() == 1


def test_comma_and_period_step_one_frame_and_pause(window, qtbot):
    doc = window.sequence.timeline.doc
    doc.set_playhead(5)
    window.activateWindow()
    qtbot.waitUntil(window.isActiveWindow, timeout=10000)
    window.viewport.plotter.setFocus()
    qtbot.keyClick(window, Qt.Key.Key_Period)
    assert doc.playhead == 6
    qtbot.keyClick(window, Qt.Key.Key_Comma)
    qtbot.keyClick(window, Qt.Key.Key_Comma)
    assert doc.playhead == 4
    window.sequence.timeline.set_playing(True)
    qtbot.keyClick(window, Qt.Key.Key_Period)
    assert not window.sequence.timeline.playing and not window.playing
