"""The Muscles tab's "Fit to reference shape…" (editor.panels.fit_dialog), on the default face: the residual
before and after tuning, the face posed at the fit with its error in the heat map, tuned sizes applied as one
undo step."""

import copy
import time

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtWidgets import QProgressDialog, QPushButton  # noqa: E402

from codec.faps import fap  # noqa: E402
from muscles.cli.face import mesh_bytes  # noqa: E402
from muscles.deform import Deformer  # noqa: E402
from tests import test_editor_support as support  # noqa: E402

default_scene, window = support.default_scene, support.window


def _target(w, tmp_path, deformer, name="shape", **values):
    x = np.zeros(68)
    for k, v in values.items():
        x[fap(k).number - 1] = v
    p = tmp_path / f"{name}.obj"
    p.write_bytes(mesh_bytes(deformer.deform(x), w.face.triangles, w.face.colors, "obj"))
    return str(p)


def test_button_in_the_muscle_panel_and_an_exact_fit(window, tmp_path):
    from editor.panels.fit_dialog import BUTTON_TEXT, open_fit_dialog

    button = window.muscle_panel.findChild(QPushButton, "fit_reference_shape")
    assert button is not None and button.text() == BUTTON_TEXT
    path = _target(window, tmp_path, window.deformer, open_jaw=300, raise_l_cornerlip=200)
    dlg = open_fit_dialog(window, path)
    assert dlg.before.relative < 1e-3 and "relative 0.000" in dlg.before_label.text()
    values = window.pose.state().values
    assert values[fap("open_jaw").index] == 300 and values[fap("raise_l_cornerlip").index] == 200
    assert values[fap("raise_r_cornerlip").index] == 0
    assert window.viewport.heat_map
    dlg.close()


def test_a_shape_only_a_torn_face_would_match_says_what_was_held_back(window, tmp_path):
    """The dialog shows the fit that holds together and names the FAPs it held back (muscles.fidelity.fit)."""
    from editor.panels.fit_dialog import open_fit_dialog

    n = fap("raise_l_cornerlip").number
    path = _target(window, tmp_path, window.deformer, raise_l_cornerlip=2 * window.rig.fold_free[n][1])
    dlg = open_fit_dialog(window, path)
    assert "held back so that the face does not fold: raise_l_cornerlip" in dlg.before_label.text()
    assert window.pose.state().values[fap("raise_l_cornerlip").index] < 2 * window.rig.fold_free[n][1]
    dlg.close()


def _torn(w, tmp_path):
    """A target whose closest pose folds the face: its fit unfolds for seconds."""
    f = fap("raise_l_cornerlip")
    return _target(w, tmp_path, w.deformer, "torn", raise_l_cornerlip=min(2 * w.rig.fold_free[f.number][1],
                                                                           f.accepted_range[1]))  # fmt: skip


def test_a_long_fit_shows_what_it_does_and_cancel_leaves_everything_as_it_was(window, tmp_path, monkeypatch):
    """The fit runs under a progress dialog saying what it does; Cancel leaves the face, the undo stack and the
    dialog's previous shape as they were, and the next shape loads."""
    from editor.panels.fit_dialog import open_fit_dialog

    dlg = open_fit_dialog(window, _target(window, tmp_path, window.deformer, "first", open_jaw=300))
    pose, undo = window.pose.state(), (window.undo_stack.count(), window.undo_stack.index())
    before = dlg.before
    labels = []

    def cancel_once_shown(progress) -> bool:
        labels.append(progress.labelText())
        times.append(time.monotonic())
        # the user sees the dialog and presses Cancel once the label has moved on
        return progress.isVisible() and "refining" in labels[-1]

    times = []
    monkeypatch.setattr(QProgressDialog, "wasCanceled", cancel_once_shown)
    assert dlg.load(_torn(window, tmp_path)) is False
    assert labels[0] == "Fitting torn…\nfitting the FAPs" and "refining on the full deformation" in labels[-1]
    assert times[-1] - times[0] < 2.5  # shown after its 0.3 s (a dialog never given a value shows after 4 s)
    assert "fitting torn cancelled" in dlg.note_label.text()
    assert window.pose.state() == pose and (window.undo_stack.count(), window.undo_stack.index()) == undo
    assert dlg.name == "first" and dlg.before is before and dlg.path_label.text() == "first.obj"
    assert dlg.tune_button.isEnabled() and dlg.show_button.isEnabled() and not dlg.apply_button.isEnabled()
    monkeypatch.undo()
    assert dlg.load(_target(window, tmp_path, window.deformer, "second", open_jaw=200))
    assert dlg.name == "second" and dlg.note_label.text() == "" and window.undo_stack.count() == undo[0] + 1
    assert window.pose.state().values[fap("open_jaw").index] == 200
    dlg.close()


def test_a_first_fit_cancelled_leaves_no_shape(window, tmp_path, monkeypatch):
    from editor.panels.fit_dialog import open_fit_dialog

    monkeypatch.setattr(QProgressDialog, "wasCanceled", lambda self: True)
    dlg = open_fit_dialog(window, _torn(window, tmp_path))
    assert dlg.target is None and dlg.before is None and "cancelled" in dlg.note_label.text()
    assert not dlg.tune_button.isEnabled() and not dlg.show_button.isEnabled()
    assert window.undo_stack.count() == 0 and not any(window.pose.state().values)
    dlg.close()


def test_tune_then_apply_is_one_undo_step(window, tmp_path, monkeypatch):
    from editor.panels.fit_dialog import open_fit_dialog

    truth = copy.deepcopy(window.rig)
    for name in ("cheek_l_lift", "cheek_r_lift"):
        truth.muscle(name).radius *= 1.3
    path = _target(window, tmp_path, Deformer(window.face, truth), "smile", raise_l_cornerlip=250,
                   stretch_l_cornerlip=150, lift_l_cheek=120)  # fmt: skip  (a face that holds together)
    dlg = open_fit_dialog(window, path)
    before = dlg.before.relative
    assert before > 0.05
    heat = np.asarray(window.viewport.mesh.point_data["weights"])
    cheek = window.rig.feature_points["5.3"]
    assert heat.max() == pytest.approx(1.0) and heat[cheek] > 0.1  # the error is where the cheek differs
    r0 = window.rig.muscle("cheek_l_lift").radius
    seen = []
    with monkeypatch.context() as mp:  # what the tuning's progress dialog shows
        mp.setattr(QProgressDialog, "wasCanceled", lambda self: seen.append((self.isVisible(), self.labelText())))
        dlg.tune(budget_s=120)
    assert any(shown and "relative" in text for shown, text in seen)
    assert any(text.startswith("Tuning muscle sizes… fitting smile\n") for _, text in seen)
    assert dlg.after.relative < 0.5 * before
    assert window.rig.muscle("cheek_l_lift").radius == r0  # nothing changes before Apply
    undo, modified = (window.undo_stack.count(), window.undo_stack.index()), window.rig_modified
    with monkeypatch.context() as mp:  # Cancel during the refit: the sizes go back, no step is left
        mp.setattr(QProgressDialog, "wasCanceled", lambda self: True)
        dlg.apply()
    assert window.rig.muscle("cheek_l_lift").radius == r0 and window.rig_modified == modified
    assert (window.undo_stack.count(), window.undo_stack.index()) == undo
    assert "cancelled" in dlg.note_label.text() and dlg.apply_button.isEnabled()
    dlg.apply()
    assert window.rig.muscle("cheek_l_lift").radius == pytest.approx(r0 * 1.3, rel=0.08)
    assert dlg.before.relative == pytest.approx(dlg.after.relative, abs=0.02)
    window.undo_stack.undo()
    assert window.rig.muscle("cheek_l_lift").radius == r0
    dlg.close()


def test_a_shape_of_another_face_is_reported_in_the_dialog(window, tmp_path):
    from editor.panels.fit_dialog import open_fit_dialog

    p = tmp_path / "other.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    dlg = open_fit_dialog(window, str(p))
    assert dlg.target is None and "3 vertices" in dlg.before_label.text()
    assert not dlg.tune_button.isEnabled() and not dlg.show_button.isEnabled()
    dlg.close()
