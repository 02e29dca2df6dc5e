"""The issue's "must show" list, on the default face: real widgets driven with pytest-qt under Xvfb,
each behaviour asserted on the mesh's points in the plotter (`window.viewport.mesh.points`)."""

import copy

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QPoint, QSettings, Qt  # noqa: E402

from codec.faps import fap  # noqa: E402


@pytest.fixture(scope="module")
def default_scene():
    from editor.scene import load_scene

    return load_scene()


@pytest.fixture
def window(qtbot, tmp_path, default_scene):
    from editor.scene import Scene
    from editor.window import MainWindow

    scene = Scene(default_scene.face, copy.deepcopy(default_scene.rig), library=default_scene.library)
    scene.rebuild_deformer()
    w = MainWindow(scene, settings=QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    w.prompt_unsaved = False
    qtbot.addWidget(w)
    w.resize(1280, 800)
    w.show()
    qtbot.waitExposed(w)
    return w


def mesh_points(w) -> np.ndarray:
    return np.array(w.viewport.mesh.points)


def fp_vertex(w, fp_id: str) -> int:
    return w.face.feature_points[fp_id]


def test_open_jaw_slider_moves_the_chin_down_by_value_times_mns(window):
    neutral = mesh_points(window)
    assert np.allclose(neutral, window.face.points)
    value = 1000
    window.fap_panel.rows[3].slider.setValue(value)
    moved = mesh_points(window)
    chin = fp_vertex(window, "2.1")
    expected = value * window.rig.fapu.MNS  # FAP 3 is in MNS, +down; the chin point follows its FAP fully
    assert moved[chin, 1] == pytest.approx(neutral[chin, 1] - expected, rel=1e-6)
    assert expected > 20  # about 26 mm on the default face: a visible opening
    brow = fp_vertex(window, "4.1")
    assert np.allclose(moved[brow], neutral[brow])
    assert np.allclose(moved, window.deformer.deform(window.resolved))


def test_changing_r_changes_which_vertices_move(window, qtbot):
    muscle = window.rig.muscle("brow_l_inner")
    window.fap_panel.rows[31].slider.setValue(400)  # raise_l_i_eyebrow
    neutral = window.face.points
    moved_before = np.linalg.norm(mesh_points(window) - neutral, axis=1) > 1e-9
    r0 = muscle.radius
    window.docks["Muscles"].raise_()
    item = window.muscle_panel.list.findItems("brow_l_inner", Qt.MatchFlag.MatchExactly)[0]
    window.muscle_panel.list.setCurrentItem(item)
    assert window.selected_muscle == "brow_l_inner"
    window.muscle_panel.spins["radius"].setValue(r0 * 1.6)
    assert muscle.radius == pytest.approx(r0 * 1.6, abs=1e-3)
    moved_after = np.linalg.norm(mesh_points(window) - neutral, axis=1) > 1e-9
    gained = moved_after & ~moved_before
    assert gained.sum() > 20 and not (moved_before & ~moved_after).any()
    centre = neutral[fp_vertex(window, muscle.point)]
    d = np.linalg.norm(neutral[gained] - centre, axis=1)
    assert d.min() >= r0 * 0.9 and d.max() <= r0 * 1.6 + 1e-6
    window.undo_stack.undo()
    assert muscle.radius == pytest.approx(r0)
    assert np.array_equal(np.linalg.norm(mesh_points(window) - neutral, axis=1) > 1e-9, moved_before)


def test_undo_restores_the_previous_points_exactly(window):
    rows = window.fap_panel.rows
    rows[3].slider.setValue(700)
    rows[12].slider.setValue(300)
    before = mesh_points(window)
    rows[31].slider.sliderPressed.emit()
    for v in (100, 250, 420):
        rows[31].slider.setValue(v)
    rows[31].slider.sliderReleased.emit()
    assert not np.array_equal(mesh_points(window), before)
    window.actions["undo"].trigger()
    assert np.array_equal(mesh_points(window), before)
    window.undo_stack.undo()
    window.undo_stack.undo()
    assert np.array_equal(mesh_points(window), window.face.points)


def test_the_lr_link_mirrors_on_the_mesh(window, qtbot):
    qtbot.mouseClick(window.fap_panel.mirror_box, Qt.MouseButton.LeftButton)
    assert window.pose.mirror
    window.fap_panel.rows[12].slider.setValue(400)  # raise_l_cornerlip; the link sets raise_r_cornerlip
    assert window.fap_panel.rows[13].slider.value() == 400
    pts, neutral = mesh_points(window), window.face.points
    left, right = fp_vertex(window, "2.4"), fp_vertex(window, "2.5")
    dl, dr = pts[left] - neutral[left], pts[right] - neutral[right]
    assert dl[1] > 5
    assert dl[1] == pytest.approx(dr[1], rel=1e-6) and dl[0] == pytest.approx(-dr[0], abs=1e-6)
    window.fap_panel.rows[13].slider.setValue(100)  # and back: right onto left
    assert window.pose.values[11] == 100


def test_r_sphere_follows_the_muscle_radius(window):
    window.set_overlay("regions", True)
    name = "brow_l_inner"
    m = window.rig.muscle(name)
    def radius():
        b = np.array(window.overlays.spheres[name].bounds).reshape(3, 2)
        return (b[:, 1] - b[:, 0]).max() / 2
    assert radius() == pytest.approx(m.radius, rel=1e-3)
    window.select_muscle(name)
    window.muscle_panel.spins["radius"].setValue(m.radius + 4)
    assert radius() == pytest.approx(m.radius, rel=1e-3)
    centre = window.face.points[fp_vertex(window, m.point)]
    assert np.allclose(window.overlays.spheres[name].center, centre, atol=1e-6)
    assert window.overlays.actors_visible("regions")


def test_ellipses_follow_a_and_outer_ratio(window):
    from muscles.model import to_frame

    window.set_overlay("ellipses", True)
    name = "mouth_upper"
    m = window.rig.muscle(name)

    def dn(which):
        c = to_frame(window.overlays.curves[name][which].points, m.centre, m.frame)
        from muscles.model import rotation_2d

        uv = c[:, :2] @ rotation_2d(m.angle)  # back to the ellipse's own axes
        return uv[:, 0] ** 2 / m.a**2 + uv[:, 1] ** 2 / m.b**2

    assert np.allclose(dn("control"), 1.0, atol=1e-6)
    assert np.allclose(dn("outer"), m.outer_ratio, atol=1e-6)
    window.select_muscle(name)
    window.muscle_panel.spins["a"].setValue(m.a * 1.2)
    window.muscle_panel.spins["outer_ratio"].setValue(m.outer_ratio + 0.5)
    assert np.allclose(dn("control"), 1.0, atol=1e-6)
    assert np.allclose(dn("outer"), m.outer_ratio, atol=1e-6)
    assert window.overlays.actors_visible("ellipses")


def test_feature_point_overlay_follows_the_face(window):
    window.set_overlay("feature_points", True)
    window.fap_panel.rows[3].slider.setValue(900)
    i = window.overlays.fp_ids.index("2.1")
    assert np.allclose(window.overlays.fp_mesh.points[i], mesh_points(window)[fp_vertex(window, "2.1")])
    window.set_overlay("feature_points", False)
    assert not window.overlays.actors_visible("feature_points")


def test_heat_map_shows_the_selected_muscles_weights(window):
    window.set_overlay("heat_map", True)
    window.select_muscle("brow_r_inner")
    w = window.deformer.weights("brow_r_inner")
    shown = np.asarray(window.viewport.mesh.point_data["weights"])
    assert np.allclose(shown, w / w.max())
    window.fap_panel.rows[3].slider.setValue(100)  # editing a FAP shows that FAP's weights
    w3 = window.deformer.weights(3)
    assert np.allclose(np.asarray(window.viewport.mesh.point_data["weights"]), w3 / w3.max())


def test_clicking_a_feature_point_in_the_view_selects_it(window, qtbot):
    # 2.10 (chin boss) faces the camera; 2.1 (the chin's lowest point) lies on the silhouette from the front
    pos = _display(window, window.face.points[fp_vertex(window, "2.10")])
    qtbot.mousePress(window.viewport.plotter, Qt.MouseButton.LeftButton, pos=pos)
    qtbot.mouseRelease(window.viewport.plotter, Qt.MouseButton.LeftButton, pos=pos)
    assert window.selected_fp == "2.10"
    assert window.fap_panel.visible_faps() == [18]


def test_status_bar_shows_fapu(window):
    assert f"MNS {window.rig.fapu.MNS:.4f}" in window.fapu_label.text()


def test_window_closes_cleanly(window):
    plotter = window.viewport.plotter
    window.close()
    assert getattr(plotter, "_closed", True)


def test_expression_joy_at_63_gives_the_librarys_joy_pose(window):
    if window.scene.library is None:
        pytest.skip("no viseme/expression library yet: " + "; ".join(window.scene.missing))
    hl = window.highlevel_panel
    combo = hl.combos["expression:select1"]
    combo.setCurrentIndex(combo.findData(1))  # joy
    hl.sliders["expression:intensity1"].setValue(63)
    joy = window.scene.library.expression(1)
    assert np.abs(joy).max() > 0
    assert np.allclose(mesh_points(window), window.deformer.deform(joy), atol=1e-9)
    assert not np.allclose(mesh_points(window), window.face.points)
    # the contributions are visible beside the low-level rows and in the panel's summary
    n = int(np.flatnonzero(np.abs(joy[2:]) > 0)[0]) + 3
    assert window.fap_panel.rows[n].contribution.text() == f"{int(round(joy[n - 1])):+d}"
    assert fap(n).name in hl.summary.text()


def test_hovering_shows_the_vertex_and_feature_point(window, qtbot):
    vid = fp_vertex(window, "2.1")
    window._on_vertex_hovered(vid)
    assert f"vertex {vid}" in window.hover_label.text() and "feature point 2.1" in window.hover_label.text()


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


def test_muscle_slider_drag_is_one_undo_step_and_rules_edit_undoes(window):
    window.select_muscle("brow_r_inner")
    m = window.rig.muscle("brow_r_inner")
    r0 = m.radius
    s = window.muscle_panel.sliders["radius"]
    s.sliderPressed.emit()
    for v in (s.value() + 50, s.value() + 100, s.value() + 150):
        s.setValue(v)
    s.sliderReleased.emit()
    assert m.radius > r0 and window.undo_stack.count() == 1
    assert window.muscle_panel.spins["radius"].value() == pytest.approx(m.radius, abs=1e-3)
    window.muscle_panel.rules_edit.setText('{"exclude": ["eyeball_r", "eyelid_upper_r", "nose"]}')
    window.muscle_panel.rules_apply.click()
    assert m.rules.exclude == ["eyeball_r", "eyelid_upper_r", "nose"] and window.undo_stack.count() == 2
    window.undo_stack.undo()
    assert "tongue" in m.rules.exclude
    window.undo_stack.undo()
    assert m.radius == pytest.approx(r0)


def test_bad_rules_are_reported_in_a_dialog_not_raised(window, monkeypatch):
    seen = []
    monkeypatch.setattr(window, "error", seen.append)
    window.select_muscle("brow_r_inner")
    window.muscle_panel.rules_edit.setText('{"exclude": ["elbow"]}')
    window.muscle_panel.rules_apply.click()
    assert "elbow" in seen[0] and window.undo_stack.count() == 0


def test_set_face_swaps_the_mesh_source(window, default_scene):
    """The seam a photo face uses: another mesh comes in, the viewport rebuilds its actor once."""
    from muscles.rig import build_rig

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
        return 0

    monkeypatch.setattr(QApplication, "exec", fake_exec)
    assert editor.app.main([]) == 0
    assert seen["vertices"] == len(default_scene.face.points)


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



def _display(window, p):
    ren = window.viewport.plotter.renderer
    ren.SetWorldPoint(*p, 1.0)
    ren.WorldToDisplay()
    x, y, _ = ren.GetDisplayPoint()
    h = window.viewport.plotter.height()
    return QPoint(int(round(x)), int(round(h - y)))


def test_shift_drag_in_the_view_sets_r_and_plain_drag_turns_the_camera(window, qtbot):
    plotter = window.viewport.plotter
    name = "brow_l_inner"
    m = window.rig.muscle(name)
    r0 = m.radius
    window.set_overlay("regions", True)
    window.select_muscle(name)
    centre = window.face.points[fp_vertex(window, m.point)]
    start = _display(window, centre)
    end = QPoint(start.x() + 40, start.y())
    # the distance 40 px away, on the plane through the control point facing the camera
    expected = np.linalg.norm(window.viewport.display_to_world(start.x() + 40, plotter.height() - start.y(), centre)
                              - centre)
    cam = plotter.camera.position
    qtbot.mousePress(plotter, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.ShiftModifier, start)
    qtbot.mouseMove(plotter, QPoint(start.x() + 20, start.y()))
    qtbot.mouseMove(plotter, end)
    qtbot.mouseRelease(plotter, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.ShiftModifier, end)
    assert m.radius == pytest.approx(expected, rel=0.05) and m.radius != pytest.approx(r0)
    assert window.undo_stack.count() == 1 and plotter.camera.position == cam
    b = np.array(window.overlays.spheres[name].bounds).reshape(3, 2)
    assert (b[:, 1] - b[:, 0]).max() / 2 == pytest.approx(m.radius, rel=1e-3)
    qtbot.mousePress(plotter, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, start)
    qtbot.mouseMove(plotter, QPoint(start.x() + 30, start.y() + 10))
    qtbot.mouseMove(plotter, end)
    qtbot.mouseRelease(plotter, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, end)
    assert plotter.camera.position != cam and window.undo_stack.count() == 1
