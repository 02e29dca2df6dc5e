"""The window's panels, undo and settings, driven through the real widgets (pytest-qt, Xvfb).

These use a small synthetic face so they do not depend on the default head; the behaviours the
issue asks to see on the default face's deformed mesh are in test_editor_window.py.
"""

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QSettings  # noqa: E402

from codec.faps import fap  # noqa: E402
from tests.test_editor_support import sphere_face  # noqa: E402


@pytest.fixture
def window(qtbot, tmp_path):
    from editor.scene import Scene
    from editor.window import MainWindow

    w = MainWindow(Scene(sphere_face()), settings=QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    w.prompt_unsaved = False
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    return w


def test_fap_panel_has_the_66_low_level_faps_with_ranges(window):
    rows = window.fap_panel.rows
    assert sorted(rows) == list(range(3, 69))
    assert len(window.fap_panel.sections) == 9
    jaw = rows[3]
    assert (jaw.slider.minimum(), jaw.slider.maximum()) == (0, fap(3).max_value)
    assert (rows[31].slider.minimum(), rows[31].slider.maximum()) == (-fap(31).max_value, fap(31).max_value)
    assert "open_jaw" in jaw.label.text() and "unit MNS" in jaw.label.toolTip()  # the unit: in the tooltip
    assert "2.1" in jaw.slider.toolTip() and "Vertical jaw displacement" in jaw.slider.toolTip()


def test_slider_edit_is_one_undo_step_per_drag(window, qtbot):
    s = window.fap_panel.rows[31].slider
    s.sliderPressed.emit()
    for v in (100, 200, 300):
        s.setValue(v)
    s.sliderReleased.emit()
    assert window.pose.values[30] == 300 and window.undo_stack.count() == 1
    assert window.fap_panel.rows[31].spin.value() == 300
    s.setValue(400)  # a click outside a drag is its own step
    assert window.undo_stack.count() == 2
    window.undo_stack.undo()
    assert window.pose.values[30] == 300 and s.value() == 300
    window.undo_stack.undo()
    assert window.pose.values[30] == 0 and s.value() == 0
    window.undo_stack.redo()
    assert window.pose.values[30] == 300


def test_spin_box_edits_the_pose(window):
    window.fap_panel.rows[3].spin.setValue(512)
    assert window.pose.values[2] == 512 and window.fap_panel.rows[3].slider.value() == 512


def test_reset_per_fap_and_per_group(window, qtbot):
    rows = window.fap_panel.rows
    rows[31].slider.setValue(100)
    rows[33].slider.setValue(100)
    rows[3].slider.setValue(100)
    window.fap_panel.expand(4)
    rows[31].reset_button.click()
    assert window.pose.values[30] == 0 and window.pose.values[32] == 100
    window.fap_panel.group_resets[4].click()
    assert window.pose.values[32] == 0 and window.pose.values[2] == 100
    window.undo_stack.undo()
    assert window.pose.values[32] == 100


def test_filter_box_hides_rows(window, qtbot):
    window.fap_panel.filter_box.setText("eyebrow")
    assert set(window.fap_panel.visible_faps()) == set(range(31, 39))
    window.fap_panel.filter_box.setText("2.1")
    assert window.fap_panel.visible_faps() == [3, 14, 15]
    window.fap_panel.filter_box.clear()
    assert len(window.fap_panel.visible_faps()) == 66


def test_mirror_link_through_the_checkbox(window):
    window.fap_panel.mirror_box.setChecked(True)
    window.fap_panel.rows[6].slider.setValue(300)
    assert window.pose.values[6] == 300 and window.fap_panel.rows[7].slider.value() == 300
    window.fap_panel.rows[24].slider.setValue(-1280)
    assert window.pose.values[22] == 1280
    assert window.actions["mirror"].isChecked()


def test_highlevel_panel_sets_fields(window):
    hl = window.highlevel_panel
    hl.combos["expression:select1"].setCurrentIndex(1)
    hl.sliders["expression:intensity1"].setValue(63)
    hl.combos["viseme:select1"].setCurrentIndex(2)
    hl.sliders["viseme:blend"].setValue(40)
    assert list(window.pose.expression[:2]) == [1, 63] and list(window.pose.viseme[:3]) == [2, 0, 40]
    window.undo_stack.undo()
    assert window.pose.viseme[2] == 63 and hl.spins["viseme:blend"].value() == 63  # back to the pick's visible default
    window.fap_panel.rows[3].slider.setValue(50)
    hl.reset_button.click()
    assert not window.pose.expression.any() and not window.pose.viseme.any() and window.pose.values[2] == 50
    assert hl.combos["expression:select1"].currentData() == 0


def test_picking_a_feature_point_shows_its_faps(window):
    vid = window.face.feature_points["2.1"]
    window._on_vertex_clicked(vid)
    assert window.selected_fp == "2.1" and window.fap_panel.visible_faps() == [3, 14, 15]


def test_pose_change_writes_points_in_place_and_renders_once(window):
    mesh_before = window.viewport.mesh
    count = window.viewport.render_count
    window.fap_panel.rows[3].slider.setValue(100)
    assert window.viewport.mesh is mesh_before and window.viewport.render_count == count + 1


def test_title_marks_unsaved_and_save_cleans(window, tmp_path):
    window.fap_panel.rows[3].slider.setValue(100)
    assert window.is_modified() and window.windowTitle().startswith("untitled *")
    assert window.save_project_to(tmp_path / "p.fbaproj")
    assert not window.is_modified() and window.windowTitle().startswith("p ")
    assert window.recent_files()[0].endswith("p.fbaproj")


def test_open_project_error_is_reported_not_raised(window, tmp_path, monkeypatch):
    bad = tmp_path / "bad.fbaproj"
    bad.write_text("{")
    seen = []
    monkeypatch.setattr(window, "error", seen.append)
    assert not window.open_file(bad)
    assert "bad.fbaproj:1:2" in seen[0]
    assert not window.open_file(tmp_path / "x.xyz") and "cannot open .xyz" in seen[1]


def test_settings_keep_geometry(window, qtbot, tmp_path):
    from editor.scene import Scene
    from editor.window import MainWindow

    hint = window.minimumSizeHint()
    target = (max(1000, hint.width()) + 37, max(700, hint.height()) + 23)
    window.resize(*target)
    size = (window.width(), window.height())
    assert size == target
    window.close()
    w2 = MainWindow(Scene(sphere_face()), settings=QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    qtbot.addWidget(w2)
    assert (w2.width(), w2.height()) == size


def test_about_dialog(window):
    box = window.show_about()
    assert "Yu Lu" in box.text()
    box.close()


def test_no_two_actions_share_a_shortcut(window):
    from PySide6.QtGui import QAction

    seen = {}
    for act in window.findChildren(QAction):
        for seq in act.shortcuts():
            key = seq.toString()
            assert key not in seen, f"{key} is both {seen[key]!r} and {act.text()!r}"
            seen[key] = act.text()
    assert "F5" in seen and "Ctrl+Z" in seen


def test_set_face_with_a_texture_draws_it(window):
    """The photo seam: a face with `texture` and `texture_coords` is drawn textured, and still deforms in place."""
    from editor.scene import Scene

    face = sphere_face()
    u = (np.arctan2(face.points[:, 0], face.points[:, 2]) / (2 * np.pi)) + 0.5
    v = face.points[:, 1] / 160 + 0.5
    face.texture_coords = np.column_stack([u, v])
    face.texture = np.zeros((8, 8, 3), np.uint8)
    face.texture[..., 1] = 255  # pure green
    window.set_scene(Scene(face))
    assert window.viewport.textured and window.viewport.actor.GetTexture() is not None
    img = window.viewport.plotter.screenshot(return_img=True)
    h, w = img.shape[:2]
    centre = img[h // 2, w // 2].astype(int)
    assert centre[1] > 100 and centre[0] < 40 and centre[2] < 40, centre
    window.viewport.set_points(face.points * 1.01)
    assert np.allclose(window.viewport.mesh.points, face.points * 1.01)


def test_the_viewport_does_not_share_the_faces_arrays(window):
    face = window.face
    colours, points = face.colors.copy(), face.points.copy()
    window.viewport.mesh.point_data["rgb"][:] = 255
    window.viewport.set_points(points + 5.0)
    assert np.array_equal(face.colors, colours) and np.array_equal(face.points, points)

