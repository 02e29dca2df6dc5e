"""The issue's "must show" list, on the default face: real widgets driven with pytest-qt under Xvfb,
each behaviour asserted on the mesh's points in the plotter (`window.viewport.mesh.points`)."""


import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QPoint, Qt  # noqa: E402

from codec.faps import fap  # noqa: E402
from tests import test_editor_support as support  # noqa: E402

# the shared fixtures, by assignment (an import would be shadowed by the test parameters)
default_scene, window = support.default_scene, support.window
mesh_points, fp_vertex, _display = support.mesh_points, support.fp_vertex, support._display


def test_open_jaw_slider_moves_the_chin_down_by_value_times_mns(window):
    neutral = mesh_points(window)
    assert np.allclose(neutral, window.face.points)
    value = 800  # inside the slider's default span (open_jaw's fold-free range, 0..999 on the default face)
    window.fap_panel.rows[3].slider.setValue(value)
    moved = mesh_points(window)
    chin = fp_vertex(window, "2.1")
    expected = value * window.rig.fapu.MNS  # FAP 3 is in MNS, +down; the chin point follows its FAP fully
    assert moved[chin, 1] == pytest.approx(neutral[chin, 1] - expected, rel=1e-6)
    assert expected > 20  # about 24 mm on the default face: a visible opening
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
    window.fap_panel.rows[12].spin.setValue(400)  # raise_l_cornerlip; the link sets raise_r_cornerlip
    assert window.fap_panel.rows[13].spin.value() == 400 and window.pose.values[12] == 400
    pts, neutral = mesh_points(window), window.face.points
    left, right = fp_vertex(window, "2.4"), fp_vertex(window, "2.5")
    dl, dr = pts[left] - neutral[left], pts[right] - neutral[right]
    assert dl[1] > 5
    assert dl[1] == pytest.approx(dr[1], rel=1e-6) and dl[0] == pytest.approx(-dr[0], abs=1e-6)
    window.fap_panel.rows[13].slider.setValue(100)  # and back: right onto left
    assert window.pose.values[11] == 100


def test_r_sphere_follows_the_muscle_radius(window):
    window.set_overlay("regions", True)
    name = "cheek_l_puff"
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


def test_a_brows_region_is_the_capsule_round_its_stretch_of_the_brow_line(window):
    """A brow's falloff runs from the brow's line and its share from its neighbours' points: its region is drawn
    round the line from its own point (round there) to the next brow point (flat there), not as a sphere."""
    from muscles.model import polyline_distance

    window.set_overlay("regions", True)
    name = "brow_l_inner"
    m = window.rig.muscle(name)
    window.select_muscle(name)
    window.muscle_panel.spins["radius"].setValue(m.radius + 4)
    region = np.asarray(window.overlays.spheres[name].points)
    p = window.face.points
    inner, middle = p[fp_vertex(window, "4.1")], p[fp_vertex(window, "4.3")]
    line = np.array([inner, middle])
    span = np.linalg.norm(middle - inner)
    along = (region - inner) @ (middle - inner) / span
    flat = along > span * (1 - 1e-6)  # the disc at the middle brow's point
    dist = polyline_distance(region, line)
    assert np.allclose(dist[~flat], m.radius, atol=0.02 * m.radius) and (dist[flat] <= m.radius * 1.001).all()
    assert flat.sum() > 10 and along.max() == pytest.approx(span, abs=1e-3 * span)
    assert along.min() == pytest.approx(-m.radius, rel=0.02)  # round beyond its own
    assert "radius" in window.muscle_panel.spins and window.overlays.actors_visible("regions")


def test_only_the_selected_muscles_r_sphere_is_drawn_unless_all_are_asked_for(window):
    window.set_overlay("regions", True)
    assert window.overlays.shown_muscles() == [m for m in window.overlays.shown_muscles()
                                               if window.rig.muscle(m).kind != "parallel"]
    window.select_muscle("brow_l_inner")
    parallel = [m for m in window.overlays.shown_muscles() if window.rig.muscle(m).kind == "parallel"]
    assert parallel == ["brow_l_inner"]
    window.actions["all_regions"].trigger()
    parallel = [m for m in window.overlays.shown_muscles() if window.rig.muscle(m).kind == "parallel"]
    assert len(parallel) == sum(m.kind == "parallel" for m in window.rig.muscles) > 1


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


def test_feature_point_ids_are_written_for_the_hovered_or_selected_group_only(window):
    window.set_overlay("feature_points", True)
    assert window.overlays.shown_labels() == []
    window._on_vertex_hovered(fp_vertex(window, "8.4"))
    shown = window.overlays.shown_labels()
    assert "8.4" in shown and all(t.startswith("8.") for t in shown)
    window.select_feature_point("2.10")
    window._on_vertex_hovered(-1)  # the pointer leaves: the selected point's group
    shown = window.overlays.shown_labels()
    assert "2.10" in shown and all(t.startswith("2.") for t in shown)


def test_heat_map_says_what_to_select_and_uses_a_perceptual_map(window, qtbot):
    window.set_overlay("heat_map", True)
    assert window.viewport.hint.GetVisibility() and "select a muscle" in window.viewport.hint.GetInput()
    assert not window.viewport.legend.GetVisibility()
    window.select_muscle("brow_r_inner")
    assert not window.viewport.hint.GetVisibility() and window.viewport.legend.GetVisibility()
    lut = window.viewport.legend.GetLookupTable()
    # viridis: dark violet at 0, yellow at 1, lightness rising all the way
    lo, hi = np.array(lut.GetTableValue(0)[:3]), np.array(lut.GetTableValue(lut.GetNumberOfTableValues() - 1)[:3])
    assert lo[2] > lo[1] and hi[0] > 0.9 and hi[1] > 0.85 and hi[2] < 0.3
    luma = [np.dot(lut.GetTableValue(i)[:3], (0.2126, 0.7152, 0.0722)) for i in range(lut.GetNumberOfTableValues())]
    assert np.all(np.diff(luma) > -1e-3)


def test_heat_map_shows_the_selected_muscles_weights(window, qtbot):
    assert not window.viewport.legend.GetVisibility()
    window.set_overlay("heat_map", True)
    window.select_muscle("brow_r_inner")
    assert window.viewport.legend.GetVisibility()
    w = window.deformer.weights("brow_r_inner")
    shown = np.asarray(window.viewport.mesh.point_data["weights"])
    assert np.allclose(shown, w / w.max())
    window.fap_panel.rows[3].slider.setValue(100)  # editing a FAP shows that FAP's weights
    w3 = window.deformer.weights(3)
    assert np.allclose(np.asarray(window.viewport.mesh.point_data["weights"]), w3 / w3.max())
    qtbot.mouseClick(window.fap_panel.rows[12].label, Qt.MouseButton.LeftButton)  # clicking a FAP's name
    w12 = window.deformer.weights(12)
    assert window.heat_source == ("fap", 12)
    assert np.allclose(np.asarray(window.viewport.mesh.point_data["weights"]), w12 / w12.max())


def test_clicking_a_feature_point_in_the_view_selects_it(window, qtbot):
    # 2.10 (chin boss) faces the camera; 2.1 (the chin's lowest point) lies on the silhouette from the front
    pos = _display(window, window.face.points[fp_vertex(window, "2.10")])
    qtbot.mousePress(window.viewport.plotter, Qt.MouseButton.LeftButton, pos=pos)
    qtbot.mouseRelease(window.viewport.plotter, Qt.MouseButton.LeftButton, pos=pos)
    assert window.selected_fp == "2.10"
    assert window.fap_panel.visible_faps() == [18]
    # the muscle that moves it is selected too (18 depress_chin)
    assert window.selected_muscle is not None and 18 in window.rig.muscle(window.selected_muscle).all_faps()
    assert window.muscle_panel.current == window.selected_muscle
    marker = np.array(window.overlays._mark_mesh.points[0])
    assert window.overlays._mark_actor.GetVisibility()
    assert np.allclose(marker, mesh_points(window)[fp_vertex(window, "2.10")])
    window.fap_panel.rows[18].slider.setValue(400)  # the marker follows the deformed point
    assert np.allclose(window.overlays._mark_mesh.points[0], mesh_points(window)[fp_vertex(window, "2.10")])
    assert not np.allclose(window.overlays._mark_mesh.points[0], marker)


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


def test_a_lip_fap_set_alone_shows_its_counterpart_moving_with_it(window):
    """A lip FAP sent alone moves its inner/outer counterpart too (`couple_lips`): the counterpart's row says so
    in its contribution column, and the face is the pose with both set."""
    inner, outer = fap("stretch_l_cornerlip"), fap("stretch_l_cornerlip_o")
    window.fap_panel.rows[inner.number].slider.setValue(100)
    assert window.fap_panel.rows[outer.number].contribution.text() == "+100"
    assert window.fap_panel.rows[inner.number].contribution.text() == ""
    both = np.zeros(68)
    both[inner.index] = both[outer.index] = 100
    assert np.allclose(mesh_points(window), window.deformer.deform(both), atol=1e-9)
    window.fap_panel.rows[outer.number].slider.setValue(-40)  # sent: it keeps its own value
    assert window.fap_panel.rows[outer.number].contribution.text() == ""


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


def test_shift_drag_in_the_view_sets_r_and_plain_drag_turns_the_camera(window, qtbot):
    from muscles.model import polyline_distance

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
    region = np.asarray(window.overlays.spheres[name].points)  # the brow's capsule round its line, of radius R
    assert polyline_distance(region, window.overlays.shapes[name].line).max() == pytest.approx(m.radius, rel=1e-3)
    qtbot.mousePress(plotter, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, start)
    qtbot.mouseMove(plotter, QPoint(start.x() + 30, start.y() + 10))
    qtbot.mouseMove(plotter, end)
    qtbot.mouseRelease(plotter, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier, end)
    assert plotter.camera.position != cam and window.undo_stack.count() == 1


def test_sliders_span_the_fold_free_range_and_the_full_range_stays_reachable(window, qtbot):
    from PySide6.QtCore import QPointF
    from PySide6.QtGui import QWheelEvent
    from PySide6.QtWidgets import QApplication

    lo, hi = window.rig.fold_free[12]  # raise_l_cornerlip
    row = window.fap_panel.rows[12]
    assert (row.slider.minimum(), row.slider.maximum()) == (lo, hi)
    # typing reaches the standard's range; the value is marked as beyond the fold-free range
    row.spin.setValue(hi + 100)
    assert window.pose.values[11] == hi + 100 and row.slider.beyond(hi + 100)
    assert row.spin.property("beyond") and "fold-free" in row.spin.toolTip()
    row.spin.setValue(0)
    assert not row.spin.property("beyond")
    # the full-range toggle
    window.fap_panel.full_box.setChecked(True)
    f = row.fap
    assert (row.slider.minimum(), row.slider.maximum()) == (f.min_value, f.max_value)
    window.fap_panel.full_box.setChecked(False)
    assert (row.slider.minimum(), row.slider.maximum()) == (lo, hi)
    # fine control: Shift + drag moves a tenth as fast as a plain drag, as one undo step
    window.undo_stack.clear()
    s = row.slider
    s.resize(200, s.height())
    y = s.height() // 2
    qtbot.mousePress(s, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.ShiftModifier, QPoint(100, y))
    for x in (120, 140, 160):
        qtbot.mouseMove(s, QPoint(x, y))
    qtbot.mouseRelease(s, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.ShiftModifier, QPoint(160, y))
    expected = round(60 * (hi - lo) / 200 * 0.1)
    assert abs(window.pose.values[11] - expected) <= 2 and window.pose.values[11] > 0
    assert window.undo_stack.count() == 1
    # the wheel: one step (a hundredth of the span) a notch, one unit with Shift
    before = window.pose.values[11]
    for mods, step in ((Qt.KeyboardModifier.NoModifier, s.singleStep()), (Qt.KeyboardModifier.ShiftModifier, 1)):
        ev = QWheelEvent(QPointF(50, y), QPointF(s.mapToGlobal(QPoint(50, y))), QPoint(0, 0), QPoint(0, 120),
                         Qt.MouseButton.NoButton, mods, Qt.ScrollPhase.NoScrollPhase, False)
        QApplication.sendEvent(s, ev)
        assert window.pose.values[11] == before + step
        before += step


def test_muscle_rules_are_edited_in_a_form_and_undo_in_one_step(window):
    window.select_muscle("brow_r_inner")
    form = window.muscle_panel.rules_form
    m = window.rig.muscle("brow_r_inner")
    before = m.rules.to_dict()
    assert form.edits["exclude"].text() == ", ".join(before["exclude"])
    form.edits["exclude"].setText(", ".join([*before["exclude"], "nose"]))
    form.edits["attenuate"].setText("eyelid_upper_r = 0.25")
    form.apply_button.click()
    assert "nose" in m.rules.exclude and m.rules.attenuate == {"eyelid_upper_r": 0.25}
    assert window.undo_stack.count() == 1
    form.edits["fade"].setText("nose 3")  # not 'group = number': said in the form, nothing applied
    form.apply_button.click()
    assert "fade" in form.error.text() and window.undo_stack.count() == 1
    window.undo_stack.undo()
    assert m.rules.to_dict() == before and form.edits["attenuate"].text() == ""


def test_an_r_that_folds_the_face_is_flagged(window, qtbot):
    window.select_muscle("brow_l_inner")
    assert window.check_folds() == "" and window.muscle_panel.fold_label.text() == ""
    m = window.rig.muscle("brow_l_inner")
    window.muscle_panel.spins["radius"].setValue(m.radius * 2)
    qtbot.waitUntil(lambda: "folds the face" in window.muscle_panel.fold_label.text(), timeout=10000)
    assert "raise_l_i_eyebrow" in window.muscle_panel.fold_label.text()
    window.undo_stack.undo()
    qtbot.waitUntil(lambda: window.muscle_panel.fold_label.text() == "", timeout=10000)


def test_a_slider_relights_only_what_moved_and_the_colours_are_those_lit_afresh(window):
    """The viewport's normals and baked colours are redone only where a slider moved the face (a brow: 2% of
    it); what is drawn must be what lighting the whole face anew gives, after every step, and after a turn of
    the camera (which lights everything again)."""
    from editor.view.shading import VertexNormals, shade  # noqa: PLC0415

    vp = window.viewport
    mesh = vp.mesh

    def afresh() -> np.ndarray:
        cam = vp.plotter.renderer.GetActiveCamera()
        n = VertexNormals(vp._triangles, mesh.n_points)(np.asarray(mesh.points))
        return shade(np.asarray(mesh.point_data["rgb"]), n, cam.GetPosition(), cam.GetFocalPoint(), vp.material)

    partial = 0
    for name, value in (("raise_l_i_eyebrow", 200), ("raise_l_i_eyebrow", 260), ("close_t_l_eyelid", 400),
                        ("open_jaw", 300)):  # fmt: skip
        window.fap_panel.rows[fap(name).number].slider.setValue(value)
        partial += vp._vertex_normals.changed is not None
        assert np.array_equal(np.asarray(mesh.point_data["shade"]), afresh())
    assert partial >= 2  # the brow's and the lid's steps went the partial way
    vp.plotter.camera.azimuth = 20.0
    vp.render()
    assert np.array_equal(np.asarray(mesh.point_data["shade"]), afresh())
