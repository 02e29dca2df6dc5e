"""A FAP's slider: spans the FAP's fold-free range by default, with fine control and the rest marked.

Why: over the standard's whole range most of a FAP's travel folds or tears the face, and a 100-pixel
slider over 0..1080 moves 10 units a pixel. The default span is the rig's `fold_free` range for the FAP
(measured by `muscles.faces.check`); the full standard range stays reachable by typing a value or with
the panel's "full range" toggle, and whatever lies beyond the fold-free range is drawn hatched red on the
groove. Shift + drag moves a tenth as fast; the wheel moves one step (a hundredth of the span) a notch,
one unit with Shift.
"""

from __future__ import annotations

from PySide6.QtCore import QRect, Qt
from PySide6.QtGui import QBrush, QColor, QPainter
from PySide6.QtWidgets import QSlider, QStyle, QStyleOptionSlider

FINE = 0.1  # Shift + drag: this fraction of the normal speed
BEYOND_COLOUR = QColor(220, 40, 40, 110)


class FapSlider(QSlider):
    def __init__(self, full: tuple[int, int]) -> None:
        super().__init__(Qt.Orientation.Horizontal)
        self.full = (int(full[0]), int(full[1]))
        self.fold_free: tuple[int, int] | None = None
        self._fine: tuple[float, int] | None = None  # (press x, value at press) during a Shift + drag
        self.setRange(*self.full)

    # -- spans ---------------------------------------------------------------------------------
    def set_span(self, fold_free: tuple[int, int] | None, full_range: bool) -> None:
        """Span the fold-free range (None: not measured, the full range) or, with `full_range`, the full one."""
        self.fold_free = None if fold_free is None else (int(fold_free[0]), int(fold_free[1]))
        lo, hi = self.full if full_range or self.fold_free is None else self.fold_free
        if hi <= lo:
            lo, hi = self.full
        self.blockSignals(True)
        self.setRange(lo, hi)
        self.blockSignals(False)
        self.setSingleStep(max(1, (hi - lo) // 100))
        self.setPageStep(max(1, (hi - lo) // 10))
        self.update()

    def beyond(self, value: int) -> bool:
        """The value lies outside the fold-free range (the face may fold there)."""
        return self.fold_free is not None and not self.fold_free[0] <= value <= self.fold_free[1]

    # -- fine control --------------------------------------------------------------------------
    def mousePressEvent(self, ev) -> None:  # noqa: N802 (Qt's names)
        if ev.button() == Qt.MouseButton.LeftButton and ev.modifiers() & Qt.KeyboardModifier.ShiftModifier:
            self._fine = (ev.position().x(), self.value())
            self.setSliderDown(True)  # sliderPressed: the panel opens one undo step for the drag
            ev.accept()
            return
        super().mousePressEvent(ev)

    def mouseMoveEvent(self, ev) -> None:  # noqa: N802
        if self._fine is not None:
            x0, v0 = self._fine
            per_pixel = (self.maximum() - self.minimum()) / max(1, self.width())
            self.setValue(int(round(v0 + (ev.position().x() - x0) * per_pixel * FINE)))
            ev.accept()
            return
        super().mouseMoveEvent(ev)

    def mouseReleaseEvent(self, ev) -> None:  # noqa: N802
        if self._fine is not None:
            self._fine = None
            self.setSliderDown(False)
            ev.accept()
            return
        super().mouseReleaseEvent(ev)

    def wheelEvent(self, ev) -> None:  # noqa: N802
        notches = ev.angleDelta().y() / 120 or ev.angleDelta().x() / 120
        if not notches:
            return super().wheelEvent(ev)
        step = 1 if ev.modifiers() & Qt.KeyboardModifier.ShiftModifier else self.singleStep()
        self.setValue(int(round(self.value() + notches * step)))
        ev.accept()

    # -- marking -------------------------------------------------------------------------------
    def paintEvent(self, ev) -> None:  # noqa: N802
        super().paintEvent(ev)
        if self.fold_free is None:
            return
        opt = QStyleOptionSlider()
        self.initStyleOption(opt)
        groove = self.style().subControlRect(QStyle.ComplexControl.CC_Slider, opt,
                                             QStyle.SubControl.SC_SliderGroove, self)
        lo, hi = self.minimum(), self.maximum()
        if hi <= lo:
            return
        painter = QPainter(self)
        painter.setPen(Qt.PenStyle.NoPen)
        painter.setBrush(QBrush(BEYOND_COLOUR, Qt.BrushStyle.BDiagPattern))

        def x_of(v: int) -> int:
            return groove.left() + int(round((v - lo) / (hi - lo) * groove.width()))

        band = QRect(0, groove.center().y() - 5, 0, 10)
        if self.fold_free[0] > lo:
            painter.drawRect(QRect(x_of(lo), band.top(), x_of(self.fold_free[0]) - x_of(lo), band.height()))
        if self.fold_free[1] < hi:
            painter.drawRect(QRect(x_of(self.fold_free[1]), band.top(), x_of(hi) - x_of(self.fold_free[1]),
                                   band.height()))
        if self.beyond(self.value()):  # a typed value past the span: the whole groove says so
            painter.setBrush(QBrush(BEYOND_COLOUR))
            painter.drawRect(QRect(groove.left(), band.top() + 3, groove.width(), band.height() - 6))
        painter.end()
