"""The high-level panel: FAP 1 (viseme select1/select2/blend) and FAP 2 (expression
select1/select2, intensity1/intensity2, init_face).

Like the FAP panel it only requests edits: `edited(key, value)` with keys `viseme:<field>` and
`expression:<field>` (the field names of `codec.sequence`), drags bracketed by `drag(key, bool)`.
Which low-level FAPs these contribute is shown in the FAP panel (the orange numbers beside each
row) and summarised here in `summary`.
"""

from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFormLayout,
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSlider,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from codec.faps import FAPS
from codec.highlevel import EXPRESSIONS, MAX_BLEND, VISEMES
from codec.sequence import EXPRESSION_FIELDS, VISEME_FIELDS


def _slider_with_spin(key: str, panel: "HighLevelPanel") -> tuple[QWidget, QSlider, QSpinBox]:
    box = QWidget()
    lay = QHBoxLayout(box)
    lay.setContentsMargins(0, 0, 0, 0)
    slider = QSlider(Qt.Orientation.Horizontal)
    slider.setRange(0, MAX_BLEND)
    slider.setObjectName(key)
    spin = QSpinBox()
    spin.setRange(0, MAX_BLEND)
    spin.setKeyboardTracking(False)
    lay.addWidget(slider, 1)
    lay.addWidget(spin)
    slider.valueChanged.connect(lambda v: panel.edited.emit(key, int(v)))
    slider.sliderPressed.connect(lambda: panel.drag.emit(key, True))
    slider.sliderReleased.connect(lambda: panel.drag.emit(key, False))
    spin.valueChanged.connect(lambda v: panel.edited.emit(key, int(v)))
    return box, slider, spin


class HighLevelPanel(QWidget):
    edited = Signal(str, object)
    drag = Signal(str, bool)
    reset = Signal(list)

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        outer = QVBoxLayout(self)
        outer.setContentsMargins(4, 4, 4, 4)
        self.combos: dict[str, QComboBox] = {}
        self.sliders: dict[str, QSlider] = {}
        self.spins: dict[str, QSpinBox] = {}
        self.checks: dict[str, QCheckBox] = {}

        vis = QGroupBox("Viseme (FAP 1)")
        vis.setToolTip("final = viseme1·blend/63 + viseme2·(1 − blend/63)")
        form = QFormLayout(vis)
        for field in ("select1", "select2"):
            combo = QComboBox()
            for v in VISEMES:
                extra = f"  /{v.phonemes}/  {v.examples}" if v.number else ""
                combo.addItem(f"{v.number}  {v.name}{extra}", v.number)
            self._wire_combo(f"viseme:{field}", combo)
            form.addRow(field, combo)
        box, s, sp = _slider_with_spin("viseme:blend", self)
        self.sliders["viseme:blend"], self.spins["viseme:blend"] = s, sp
        form.addRow("blend", box)
        outer.addWidget(vis)

        expr = QGroupBox("Expression (FAP 2)")
        expr.setToolTip("final = expression1·intensity1/63 + expression2·intensity2/63")
        form = QFormLayout(expr)
        for sel, inten in (("select1", "intensity1"), ("select2", "intensity2")):
            combo = QComboBox()
            for e in EXPRESSIONS:
                combo.addItem(f"{e.number}  {e.name}", e.number)
                combo.setItemData(combo.count() - 1, e.definition, Qt.ItemDataRole.ToolTipRole)
            self._wire_combo(f"expression:{sel}", combo)
            form.addRow(sel, combo)
            box, s, sp = _slider_with_spin(f"expression:{inten}", self)
            self.sliders[f"expression:{inten}"], self.spins[f"expression:{inten}"] = s, sp
            form.addRow(inten, box)
        init = QCheckBox("init_face: reset to neutral before FAPs 3–68")
        init.toggled.connect(lambda on: self.edited.emit("expression:init_face", int(on)))
        self.checks["expression:init_face"] = init
        form.addRow(init)
        outer.addWidget(expr)
        self.reset_button = QPushButton("reset viseme and expression")
        self.reset_button.clicked.connect(lambda: self.reset.emit([1, 2]))
        outer.addWidget(self.reset_button)

        self.summary = QLabel("")
        self.summary.setWordWrap(True)
        self.summary.setTextFormat(Qt.TextFormat.RichText)
        heading = QLabel("<b>Low-level FAPs the high-level ones contribute</b> (also shown in orange beside each FAP)")
        heading.setWordWrap(True)
        outer.addWidget(heading)
        outer.addWidget(self.summary)
        outer.addStretch(1)

    def _wire_combo(self, key: str, combo: QComboBox) -> None:
        combo.setObjectName(key)
        combo.setSizeAdjustPolicy(QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        combo.setMinimumContentsLength(9)
        combo.currentIndexChanged.connect(lambda _i: self.edited.emit(key, int(combo.currentData())))
        self.combos[key] = combo

    def show_pose(self, viseme, expression, contributions=None) -> None:
        values = {f"viseme:{n}": int(v) for n, v in zip(VISEME_FIELDS, viseme, strict=True)}
        values.update({f"expression:{n}": int(v) for n, v in zip(EXPRESSION_FIELDS, expression, strict=True)})
        for key, w in self.combos.items():
            i = w.findData(values[key])
            if i >= 0 and w.currentIndex() != i:
                w.blockSignals(True)
                w.setCurrentIndex(i)
                w.blockSignals(False)
        for d in (self.sliders, self.spins):
            for key, w in d.items():
                if w.value() != values[key]:
                    w.blockSignals(True)
                    w.setValue(values[key])
                    w.blockSignals(False)
        for key, w in self.checks.items():
            if w.isChecked() != bool(values[key]):
                w.blockSignals(True)
                w.setChecked(bool(values[key]))
                w.blockSignals(False)
        if contributions is not None:
            parts = [f"{FAPS[i].name} <b>{int(c):+d}</b>" for i, c in enumerate(contributions) if c]
            self.summary.setText(", ".join(parts) if parts else "<i>none</i>")
