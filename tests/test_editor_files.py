"""The window's files, settings, status bar and life cycle on the default face (pytest-qt, Xvfb)."""

import copy

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QSettings  # noqa: E402

from tests import test_editor_support as support  # noqa: E402

# the shared fixtures, by assignment (an import would be shadowed by the test parameters)
default_scene, window = support.default_scene, support.window
mesh_points, fp_vertex, _display = support.mesh_points, support.fp_vertex, support._display


def test_status_bar_shows_fapu(window):
    assert f"MNS {window.rig.fapu.MNS:.4f}" in window.fapu_label.text()


def test_window_closes_cleanly(window):
    plotter = window.viewport.plotter
    window.close()
    assert getattr(plotter, "_closed", True)


def test_hovering_shows_the_vertex_and_feature_point(window, qtbot):
    from PySide6.QtCore import QEvent, QPointF, Qt
    from PySide6.QtGui import QMouseEvent
    from PySide6.QtWidgets import QApplication

    pos = _display(window, window.face.points[fp_vertex(window, "2.10")])
    # the move is sent to the view itself: a button-less QTest move is not always delivered to a native child
    # window under the test runner's virtual screen (presses and drags are)
    plotter = window.viewport.plotter
    ev = QMouseEvent(QEvent.Type.MouseMove, QPointF(pos), QPointF(plotter.mapToGlobal(pos)), Qt.MouseButton.NoButton,
                     Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(plotter, ev)
    qtbot.waitUntil(lambda: "feature point 2.10" in window.hover_label.text(), timeout=10000)
    assert "vertex " in window.hover_label.text() and " mm" in window.hover_label.text()


def test_pose_library_save_and_load_back(window, tmp_path):
    window.fap_panel.rows[3].slider.setValue(600)
    window.fap_panel.rows[31].spin.setValue(120)
    pose = window.pose.state()
    points = mesh_points(window)
    assert window.save_pose("half open", tmp_path / "poses.json")
    window.reset_pose()
    assert np.allclose(mesh_points(window), window.face.points)
    from editor.user_library import load_pose_library

    assert load_pose_library(tmp_path / "poses.json").get("half open") == pose
    window.pose_menu.actions()[0].trigger()
    assert np.array_equal(mesh_points(window), points)


def test_project_roundtrip_with_tuned_rig(window, tmp_path, qtbot, default_scene):
    from editor.scene import Scene
    from editor.window import MainWindow

    window.select_muscle("brow_l_inner")
    window.muscle_panel.spins["radius"].setValue(window.rig.muscle("brow_l_inner").radius + 5)
    window.fap_panel.rows[31].slider.setValue(300)
    assert window.save_rig(tmp_path / "rig.json")
    assert window.save_project_to(tmp_path / "p.fbaproj")
    points = mesh_points(window)
    w2 = MainWindow(Scene(default_scene.face, copy.deepcopy(default_scene.rig), library=default_scene.library),
                    settings=QSettings(str(tmp_path / "s2.ini"), QSettings.Format.IniFormat))
    w2.prompt_unsaved = False
    qtbot.addWidget(w2)
    assert w2.open_project(tmp_path / "p.fbaproj")
    assert np.allclose(mesh_points(w2), points)
    assert w2.rig.muscle("brow_l_inner").radius == pytest.approx(window.rig.muscle("brow_l_inner").radius)


def test_saving_the_project_saves_a_tuned_rig_beside_it(window, tmp_path):
    window.select_muscle("brow_l_inner")
    r = window.rig.muscle("brow_l_inner").radius + 3
    window.muscle_panel.spins["radius"].setValue(r)
    assert window.save_project_to(tmp_path / "q.fbaproj")
    from editor.project import load_project
    from muscles.rig_file import load_rig

    p = load_project(tmp_path / "q.fbaproj")
    assert p.rig == str(tmp_path / "q.rig.json")
    assert load_rig(p.rig).muscle("brow_l_inner").radius == pytest.approx(r)


def test_unsaved_changes_prompt_on_close(window, monkeypatch):
    from PySide6.QtWidgets import QMessageBox

    window.prompt_unsaved = True
    window.fap_panel.rows[3].slider.setValue(300)
    asked = []

    def answer(button):
        def ask(*args, **kwargs):
            asked.append(args[2])
            return button
        return ask

    monkeypatch.setattr(QMessageBox, "question", answer(QMessageBox.StandardButton.Cancel))
    assert not window.close() and window.isVisible()
    assert "unsaved changes" in asked[0]
    monkeypatch.setattr(QMessageBox, "question", answer(QMessageBox.StandardButton.Discard))
    assert window.close()


def test_bad_rules_are_reported_in_a_dialog_not_raised(window, monkeypatch):
    seen = []
    monkeypatch.setattr(window, "error", seen.append)
    window.select_muscle("brow_r_inner")
    window.muscle_panel.rules_edit.setText('{"exclude": ["elbow"]}')
    window.muscle_panel.rules_apply.click()
    assert "elbow" in seen[0] and window.undo_stack.count() == 0


def test_set_face_swaps_the_mesh_source(window, default_scene):
    """The seam a photo face uses: another mesh comes in, the viewport rebuilds its actor once."""
    from muscles.rig_build import build_rig

    face = copy.deepcopy(default_scene.face)
    face.points = face.points * 1.1
    window.fap_panel.rows[3].slider.setValue(500)
    window.set_face(face, build_rig(face))
    assert np.allclose(mesh_points(window)[fp_vertex(window, "4.1")], face.points[fp_vertex(window, "4.1")])
    assert mesh_points(window)[fp_vertex(window, "2.1"), 1] < face.points[fp_vertex(window, "2.1"), 1] - 10
    assert window.pose.values[2] == 500


def test_fba_studio_main_opens_the_default_face(qtbot, monkeypatch, tmp_path, default_scene):
    from PySide6.QtWidgets import QApplication

    import editor.app
    from editor import window as window_mod

    ini = str(tmp_path / "m.ini")
    monkeypatch.setattr(window_mod, "QSettings", lambda *a: QSettings(ini, QSettings.Format.IniFormat))
    seen = {}

    def fake_exec(*_args):
        shown = [x for x in QApplication.topLevelWidgets() if isinstance(x, window_mod.MainWindow) and x.isVisible()]
        assert len(shown) == 1
        w = shown[0]
        seen["vertices"] = w.viewport.mesh.n_points
        w.prompt_unsaved = False
        w.close()
        w.deleteLater()  # as the real exec's end would: no window of this test outlives it
        return 0

    monkeypatch.setattr(QApplication, "exec", fake_exec)
    assert editor.app.main([]) == 0
    assert seen["vertices"] == len(default_scene.face.points)
    qtbot.waitUntil(lambda: not [x for x in QApplication.topLevelWidgets() if isinstance(x, window_mod.MainWindow)],
                    timeout=10000)  # fmt: skip


def test_closing_releases_the_window(qtbot, tmp_path, default_scene, monkeypatch):
    """The window's own parts leave nothing behind (extensions are another part's business: left out)."""
    import gc
    import weakref

    from PySide6.QtCore import QEvent
    from PySide6.QtWidgets import QApplication

    from editor.scene import Scene
    from editor.window import MainWindow

    monkeypatch.setattr(MainWindow, "_install_extensions", lambda self: None)
    w = MainWindow(Scene(default_scene.face, copy.deepcopy(default_scene.rig)),
                   settings=QSettings(str(tmp_path / "c.ini"), QSettings.Format.IniFormat))
    w.show()
    qtbot.waitExposed(w)
    w.fap_panel.rows[3].slider.setValue(100)
    w.prompt_unsaved = False
    plotter = w.viewport.plotter
    ref = weakref.ref(w)
    assert w.close()
    assert plotter._closed
    w.deleteLater()
    del w
    QApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete.value)
    QApplication.processEvents()
    gc.collect()
    assert ref() is None


def test_recent_files_menu_reopens_a_project(window, tmp_path):
    window.fap_panel.rows[3].slider.setValue(321)
    assert window.save_project_to(tmp_path / "r.fbaproj")
    window.reset_pose()
    window.undo_stack.setClean()
    acts = window.recent_menu.actions()
    assert acts and acts[0].text() == "r.fbaproj"
    acts[0].trigger()
    assert window.pose.values[2] == 321


def test_keyboard_undo_and_redo(window, qtbot):
    from PySide6.QtCore import Qt

    window.fap_panel.rows[3].spin.setValue(222)
    window.activateWindow()
    qtbot.waitUntil(window.isActiveWindow, timeout=10000)
    window.docks["FAPs"].setFocus()
    qtbot.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier)
    assert window.pose.values[2] == 0
    qtbot.keyClick(window, Qt.Key.Key_Z, Qt.KeyboardModifier.ControlModifier | Qt.KeyboardModifier.ShiftModifier)
    assert window.pose.values[2] == 222


def test_picking_down_the_midline_hits_the_front_of_the_face(window):
    """In the front view the middle pixel column lies in the face's plane of symmetry; a ray through a pixel's
    corner ran along the midline's edges and VTK missed both triangles of some (the chin picked the back of
    the neck, and hovering over 2.10 showed no feature point)."""
    vp = window.viewport
    p = window.face.points
    for fid in ("2.10", "2.1", "9.3", "2.2"):
        x, y = vp.world_to_display(p[[window.face.feature_points[fid]]])[0]
        for dy in range(-6, 7):
            vid = vp.pick_vertex(int(x), int(y) + dy)
            assert vid >= 0 and p[vid, 2] > 40, (fid, dy, vid)  # the face, not the back of the head or neck
