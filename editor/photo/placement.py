"""The placement dialog: a photo, the anchors a person clicks, and every feature point draggable.

A QGraphicsView shows the picture (the model's pixels are the scene's units) and one small disc per
feature point; anchors are bigger. In anchor mode a click places the next anchor; once all are placed
the model fits the rest and every disc can be dragged. The state is `PlacementModel` (no Qt), so this
file only shows it and forwards clicks and drags.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6.QtCore import QPointF, Qt, Signal
from PySide6.QtGui import QBrush, QColor, QImage, QPainter, QPen, QPixmap
from PySide6.QtWidgets import (
    QDialog,
    QFileDialog,
    QGraphicsEllipseItem,
    QGraphicsItem,
    QGraphicsPixmapItem,
    QGraphicsScene,
    QGraphicsSimpleTextItem,
    QGraphicsView,
    QHBoxLayout,
    QLabel,
    QMessageBox,
    QPushButton,
    QVBoxLayout,
)

from codec.errors import FbaError
from editor.photo.placement_model import PlacementModel
from muscles.photo.face import ANCHOR_IDS, PhotoFace

ANCHOR_COLOUR = QColor(255, 200, 0)
POINT_COLOUR = QColor(0, 220, 255)
POINT_RADIUS = 4.0  # screen pixels (the discs ignore the view's zoom)


def qimage(rgb: np.ndarray) -> QImage:
    a = np.ascontiguousarray(rgb[:, :, :3])
    h, w = a.shape[:2]
    return QImage(a.data, w, h, 3 * w, QImage.Format.Format_RGB888).copy()


class PointItem(QGraphicsEllipseItem):
    """A draggable disc for one feature point; tells the view when a drag ends."""

    def __init__(self, fp: str, anchor: bool, view: "PlacementView") -> None:
        r = POINT_RADIUS * (1.5 if anchor else 1.0)
        super().__init__(-r, -r, 2 * r, 2 * r)
        self.fp = fp
        self._view = view
        colour = ANCHOR_COLOUR if anchor else POINT_COLOUR
        self.setBrush(QBrush(colour))
        self.setPen(QPen(QColor(0, 0, 0), 1))
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIsMovable)
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIsSelectable)
        self.setToolTip(fp)
        self.setZValue(2 if anchor else 1)

    def mouseReleaseEvent(self, event) -> None:  # noqa: N802 (Qt's name)
        super().mouseReleaseEvent(event)
        self._view.item_dropped(self)


class PlacementView(QGraphicsView):
    """The picture and its points."""

    error = Signal(str)

    def __init__(self, model: PlacementModel, parent=None) -> None:
        super().__init__(parent)
        self.model = model
        self.setScene(QGraphicsScene(self))
        self.setRenderHint(QPainter.RenderHint.Antialiasing)
        self.setDragMode(QGraphicsView.DragMode.NoDrag)
        self.pixmap_item: QGraphicsPixmapItem | None = None
        self.items_by_fp: dict[str, PointItem] = {}
        self.labels: dict[str, QGraphicsSimpleTextItem] = {}
        self.show_labels = True
        model.changed.connect(self.sync)

    # -- model -> view --------------------------------------------------------------------------------
    def sync(self, fp: str = "") -> None:
        if fp and fp in self.items_by_fp and fp in self.model.points:
            self._place(fp, self.model.points[fp])
            return
        sc = self.scene()
        sc.clear()
        self.items_by_fp, self.labels, self.pixmap_item = {}, {}, None
        if self.model.image is None:
            return
        self.pixmap_item = sc.addPixmap(QPixmap.fromImage(qimage(self.model.image)))
        self.pixmap_item.setOffset(-0.5, -0.5)  # pixel centres at integer coordinates, like the model
        self.pixmap_item.setTransformationMode(Qt.TransformationMode.SmoothTransformation)
        shown = self.model.points or self.model.anchors
        for k, xy in shown.items():
            item = PointItem(k, k in ANCHOR_IDS, self)
            sc.addItem(item)
            self.items_by_fp[k] = item
            label = QGraphicsSimpleTextItem(k)
            label.setBrush(QBrush(QColor(255, 255, 255)))
            label.setFlag(QGraphicsItem.GraphicsItemFlag.ItemIgnoresTransformations)
            label.setVisible(self.show_labels)
            sc.addItem(label)
            self.labels[k] = label
            self._place(k, xy)
        self.fit()

    def _place(self, fp: str, xy: tuple[float, float]) -> None:
        self.items_by_fp[fp].setPos(QPointF(*xy))
        self.labels[fp].setPos(QPointF(*xy))

    def fit(self) -> None:
        """Show the whole picture, or the face with a margin once its points are placed."""
        if self.pixmap_item is None:
            return
        pts = np.array(list(self.model.points.values())) if self.model.points else None
        if pts is None or len(pts) < 3:
            self.fitInView(self.pixmap_item, Qt.AspectRatioMode.KeepAspectRatio)
            return
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        m = 0.25 * float(max(hi - lo))
        self.fitInView(lo[0] - m, lo[1] - m, hi[0] - lo[0] + 2 * m, hi[1] - lo[1] + 2 * m,
                       Qt.AspectRatioMode.KeepAspectRatio)  # fmt: skip

    def wheelEvent(self, event) -> None:  # noqa: N802
        """Zoom about the pointer."""
        factor = 1.25 if event.angleDelta().y() > 0 else 0.8
        self.setTransformationAnchor(QGraphicsView.ViewportAnchor.AnchorUnderMouse)
        self.scale(factor, factor)

    def resizeEvent(self, event) -> None:  # noqa: N802
        super().resizeEvent(event)
        self.fit()

    # -- view -> model --------------------------------------------------------------------------------
    def mousePressEvent(self, event) -> None:  # noqa: N802
        if self.model.next_anchor is not None and event.button() == Qt.MouseButton.LeftButton:
            p = self.mapToScene(event.position().toPoint())
            try:
                self.model.click(p.x(), p.y())
            except FbaError as e:
                self.error.emit(str(e))
            return
        super().mousePressEvent(event)

    def keyPressEvent(self, event) -> None:  # noqa: N802
        """Arrow keys nudge the selected points by half a pixel (Shift: 5 pixels)."""
        steps = {Qt.Key.Key_Left: (-1, 0), Qt.Key.Key_Right: (1, 0), Qt.Key.Key_Up: (0, -1), Qt.Key.Key_Down: (0, 1)}
        step = steps.get(Qt.Key(event.key()))
        chosen = [i for i in self.scene().selectedItems() if isinstance(i, PointItem)]
        if step is None or not chosen:
            super().keyPressEvent(event)
            return
        size = 5.0 if event.modifiers() & Qt.KeyboardModifier.ShiftModifier else 0.5
        for item in chosen:
            x, y = self.model.points[item.fp]
            try:
                self.model.move(item.fp, x + step[0] * size, y + step[1] * size)
            except FbaError as e:
                self.error.emit(str(e))

    def item_dropped(self, item: PointItem) -> None:
        pos = item.pos()
        try:
            self.model.move(item.fp, pos.x(), pos.y())
        except FbaError as e:
            self.error.emit(str(e))
            self._place(item.fp, self.model.points[item.fp])

    def view_position(self, xy: tuple[float, float]):
        """Widget coordinates of an image point (for tests and for tooltips)."""
        return self.mapFromScene(QPointF(*xy))


class PhotoPlacementDialog(QDialog):
    """Open a photo, click the anchors, correct the fitted points, save; `photo_face()` gives the result."""

    def __init__(self, parent=None, model: PlacementModel | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Photo face: place the feature points")
        self.model = model or PlacementModel()
        self.view = PlacementView(self.model, self)
        self.prompt = QLabel()
        self.prompt.setWordWrap(True)
        self.buttons: dict[str, QPushButton] = {}
        row = QHBoxLayout()
        for key, text, slot in (
            ("open", "Open image…", self.open_image_dialog),
            ("demo", "Demo photo", self.open_demo),
            ("load", "Open photo face…", self.load_dialog),
            ("restart", "Restart anchors", self.model.restart),
            ("save", "Save…", self.save_dialog),
            ("use", "Use in editor", self.accept),
        ):
            b = QPushButton(text)
            b.clicked.connect(slot)
            row.addWidget(b)
            self.buttons[key] = b
        lay = QVBoxLayout(self)
        lay.addWidget(self.prompt)
        lay.addWidget(self.view, 1)
        lay.addLayout(row)
        self.resize(900, 900)
        self.model.changed.connect(self._update)
        self.view.error.connect(self.show_error)
        self.last_error: str | None = None
        self._update()

    def _update(self, *_args) -> None:
        self.prompt.setText(self.model.prompt())
        placed = bool(self.model.points)
        self.buttons["save"].setEnabled(placed)
        self.buttons["use"].setEnabled(placed)
        self.buttons["restart"].setEnabled(self.model.image is not None)

    def show_error(self, text: str) -> None:
        self.last_error = text
        self.prompt.setText(f"<b>{text}</b><br>{self.model.prompt()}")

    def _guard(self, fn, *args) -> bool:
        try:
            fn(*args)
        except FbaError as e:
            self.last_error = str(e)
            QMessageBox.warning(self, "Photo face", str(e))
            return False
        return True

    def open_image(self, path: "str | Path") -> bool:
        return self._guard(self.model.open_image, path)

    def open_demo(self) -> bool:
        return self._guard(self.model.open_demo)

    def load(self, path: "str | Path") -> bool:
        return self._guard(self.model.load, path)

    def save(self, path: "str | Path") -> bool:
        return self._guard(self.model.save, path)

    def open_image_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open a portrait", "", "Images (*.png *.jpg *.jpeg)")
        if path:
            self.open_image(path)

    def load_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open a photo face", "", "Photo faces (*.json)")
        if path:
            self.load(path)

    def save_dialog(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save the photo face", "", "Photo faces (*.json)")
        if path:
            self.save(path if path.endswith(".json") else path + ".json")

    def photo_face(self) -> PhotoFace:
        return self.model.photo_face()
