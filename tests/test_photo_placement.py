"""The placement flow with real widgets: click the anchors, the points are fitted, drag one, save, reload."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from PySide6.QtCore import QEvent, QPointF, Qt
from PySide6.QtGui import QMouseEvent
from PySide6.QtWidgets import QApplication

from editor.photo.placement import PhotoPlacementDialog
from editor.photo.placement_model import PlacementModel
from muscles.photo.face import ANCHOR_IDS, PhotoFaceError, load_photo_face
from tests.test_photo import DEMO, noise_image

pytestmark = pytest.mark.gui
DEMO_POINTS = json.loads(DEMO.read_text())["points"]


@pytest.fixture
def photo_png(tmp_path: Path) -> Path:
    p = tmp_path / "portrait.png"
    iio.imwrite(p, noise_image())
    return p


@pytest.fixture
def dialog(qtbot, photo_png) -> PhotoPlacementDialog:
    d = PhotoPlacementDialog()
    qtbot.addWidget(d)
    d.show()
    qtbot.waitExposed(d)
    assert d.open_image(photo_png)
    return d


def click_image(qtbot, dialog: PhotoPlacementDialog, xy) -> None:
    pos = dialog.view.view_position(tuple(xy))
    qtbot.mouseClick(dialog.view.viewport(), Qt.MouseButton.LeftButton, pos=pos)


def drag_image(dialog: PhotoPlacementDialog, qtbot, start, end, steps: int = 5) -> None:
    """Press at start, move with the button held, release at end (QTest moves carry no buttons)."""
    vp = dialog.view.viewport()
    a = dialog.view.view_position(tuple(start))
    b = dialog.view.view_position(tuple(end))
    qtbot.mousePress(vp, Qt.MouseButton.LeftButton, pos=a)
    for i in range(1, steps + 1):
        p = QPointF(a) + (QPointF(b) - QPointF(a)) * (i / steps)
        ev = QMouseEvent(QEvent.Type.MouseMove, p, vp.mapToGlobal(p), Qt.MouseButton.NoButton,
                         Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier)  # fmt: skip
        QApplication.sendEvent(vp, ev)
    qtbot.mouseRelease(vp, Qt.MouseButton.LeftButton, pos=b)


def scene_step(dialog: PhotoPlacementDialog) -> float:
    """Image pixels per widget pixel (the view's zoom), the precision of a click."""
    return 1.0 / dialog.view.transform().m11()


def test_click_anchors_fit_drag_save_reload(qtbot, dialog, tmp_path):
    model = dialog.model
    assert model.next_anchor == "3.5" and "LEFT eye" in dialog.prompt.text()
    assert not dialog.buttons["save"].isEnabled()
    for k in ANCHOR_IDS:
        assert model.next_anchor == k
        click_image(qtbot, dialog, DEMO_POINTS[k])
    tol = 1.5 * scene_step(dialog)
    # the anchors are where they were clicked, and every other visible point was fitted
    assert model.next_anchor is None and len(model.points) > 60
    for k in ANCHOR_IDS:
        np.testing.assert_allclose(model.points[k], DEMO_POINTS[k], atol=tol)
    assert dialog.buttons["save"].isEnabled() and "Drag" in dialog.prompt.text()
    assert set(dialog.view.items_by_fp) == set(model.points)
    # fitted points land near a person's placement (the default face's layout carried by the anchors)
    es0 = DEMO_POINTS["3.5"][0] - DEMO_POINTS["3.6"][0]
    errs = [np.hypot(*(np.subtract(model.points[k], v))) for k, v in DEMO_POINTS.items() if k in model.points]
    assert np.median(errs) < 0.3 * es0
    # the fitted layout is a usable photo face (FAPU positive, inside the image)
    assert model.photo_face().fapu().MW > 0

    # drag the left inner brow 12 px up and 6 px to the right
    start = model.points["4.1"]
    end = (start[0] + 6.0, start[1] - 12.0)
    drag_image(dialog, qtbot, start, end)
    np.testing.assert_allclose(model.points["4.1"], end, atol=tol)
    item_pos = dialog.view.items_by_fp["4.1"].pos()
    np.testing.assert_allclose((item_pos.x(), item_pos.y()), end, atol=tol)

    out = tmp_path / "me.json"
    assert dialog.save(out)
    data = json.loads(out.read_text())
    assert data["format"] == "fba-photo-face" and data["version"] == 1
    assert data["image"] == "portrait.png"  # relative to the file, so the pair can move together
    assert not model.modified

    again = PhotoPlacementDialog()
    qtbot.addWidget(again)
    assert again.load(out)
    assert again.model.points.keys() == model.points.keys()
    for k, v in model.points.items():
        np.testing.assert_allclose(again.model.points[k], v, atol=0.01)
    assert np.array_equal(again.model.image, model.image)
    assert set(again.view.items_by_fp) == set(model.points)
    face = load_photo_face(out)
    np.testing.assert_allclose(face.points["4.1"], end, atol=tol)


def test_click_outside_the_image_is_refused_with_a_message(qtbot, dialog):
    click_image(qtbot, dialog, (-40.0, 100.0))
    assert dialog.model.next_anchor == "3.5"
    assert "outside" in (dialog.last_error or "")


def test_restart_forgets_the_anchors(qtbot, dialog):
    click_image(qtbot, dialog, DEMO_POINTS["3.5"])
    assert dialog.model.next_anchor == "3.6"
    dialog.buttons["restart"].click()
    assert dialog.model.next_anchor == "3.5" and not dialog.model.anchors


def test_model_refuses_mirrored_anchors_and_saving_unplaced_points(photo_png):
    m = PlacementModel()
    m.open_image(photo_png)
    with pytest.raises(PhotoFaceError, match="not placed"):
        m.photo_face()
    mirrored = {k: (512 - DEMO_POINTS[k][0], DEMO_POINTS[k][1]) for k in ANCHOR_IDS}
    with pytest.raises(PhotoFaceError, match="mirrored"):
        for k in ANCHOR_IDS:
            m.click(*mirrored[k])
    assert m.next_anchor == ANCHOR_IDS[-1] and not m.points  # the last click can be made again


def test_arrow_keys_nudge_the_selected_point(qtbot, dialog):
    for k in ANCHOR_IDS:
        click_image(qtbot, dialog, DEMO_POINTS[k])
    item = dialog.view.items_by_fp["9.15"]
    item.setSelected(True)
    x, y = dialog.model.points["9.15"]
    qtbot.keyClick(dialog.view, Qt.Key.Key_Right)
    qtbot.keyClick(dialog.view, Qt.Key.Key_Up, Qt.KeyboardModifier.ShiftModifier)
    np.testing.assert_allclose(dialog.model.points["9.15"], (x + 0.5, y - 5.0))
    np.testing.assert_allclose((item.pos().x(), item.pos().y()), (x + 0.5, y - 5.0))
