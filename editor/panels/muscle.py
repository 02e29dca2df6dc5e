"""The muscle panel: the rig's muscles, and the selected one's parameters and rules.

Requests only, like the other panels: `selected(name)`, `edited(key, value)` with key
`muscle:<name>:<param>`, drags bracketed by `drag(key, bool)`, and `rules_edited(name, json)`.
The window applies them through `editor.tuning.MuscleTuning` on the undo stack.
"""

from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QDoubleSpinBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QListWidget,
    QPushButton,
    QSlider,
    QVBoxLayout,
    QWidget,
)

from codec.faps import FAPS
from editor.panels.rules_form import RulesForm

SLIDER_STEPS = 1000


class MusclePanel(QWidget):
    selected = Signal(str)
    edited = Signal(str, object)
    drag = Signal(str, bool)
    rules_edited = Signal(str, str)

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        self.list = QListWidget()
        self.list.setMaximumHeight(220)
        lay.addWidget(self.list)
        self.info = QLabel("")
        self.info.setWordWrap(True)
        lay.addWidget(self.info)
        self.form_host = QWidget()
        self.form = QFormLayout(self.form_host)
        self.form.setContentsMargins(0, 0, 0, 0)
        lay.addWidget(self.form_host)
        #: a parameter that folds the face is flagged here (the window checks after each edit)
        self.fold_label = QLabel("")
        self.fold_label.setWordWrap(True)
        self.fold_label.setStyleSheet("color:#c03020")
        lay.addWidget(self.fold_label)
        lay.addWidget(QLabel("<b>rules</b>"))
        self.rules_form = RulesForm()
        lay.addWidget(self.rules_form)
        self.rules_edit = QLineEdit()
        self.rules_edit.setToolTip("the same rules as the rig file's JSON")
        self.rules_apply = QPushButton("apply JSON")
        rules_row = QHBoxLayout()
        rules_row.addWidget(QLabel("as JSON"))
        rules_row.addWidget(self.rules_edit, 1)
        rules_row.addWidget(self.rules_apply)
        lay.addLayout(rules_row)
        lay.addStretch(1)
        self.spins: dict[str, QDoubleSpinBox] = {}
        self.sliders: dict[str, QSlider] = {}
        self._ranges: dict[str, tuple[float, float]] = {}
        self.current: str | None = None
        self.list.currentTextChanged.connect(lambda t: t and self.selected.emit(t))
        self.rules_apply.clicked.connect(lambda: self.current and self.rules_edited.emit(self.current,
                                                                                        self.rules_edit.text()))
        self.rules_edit.returnPressed.connect(self.rules_apply.click)
        self.rules_form.applied.connect(lambda text: self.current and self.rules_edited.emit(self.current, text))

    def set_muscles(self, names: list[str]) -> None:
        self.list.blockSignals(True)
        self.list.clear()
        self.list.addItems(names)
        self.list.blockSignals(False)
        self.current = None
        self._clear_form()

    def _clear_form(self) -> None:
        while self.form.rowCount():
            self.form.removeRow(0)
        self.spins, self.sliders, self._ranges = {}, {}, {}

    def show_muscle(self, name: str, kind: str, faps: list[int], params: dict, values: dict, rules: str,
                    ranges: dict) -> None:
        """Build the form for a muscle (params: name -> (label, low, high); ranges: slider range per param)."""
        self.current = name
        items = self.list.findItems(name, Qt.MatchFlag.MatchExactly)
        if items and self.list.currentItem() is not items[0]:
            self.list.blockSignals(True)
            self.list.setCurrentItem(items[0])
            self.list.blockSignals(False)
        self.info.setText(f"<b>{name}</b> ({kind}) moves " + ", ".join(f"{n} {FAPS[n - 1].name}" for n in faps))
        self._clear_form()
        for param, (label, low, high) in params.items():
            key = f"muscle:{name}:{param}"
            lo, hi = ranges.get(param, (low, high))
            spin = QDoubleSpinBox()
            spin.setDecimals(3)
            spin.setRange(max(low + 1e-3, -1e6), high)
            spin.setSingleStep(0.5 if "mm" in label else 0.05)
            spin.setKeyboardTracking(False)
            spin.setValue(values[param])
            slider = QSlider(Qt.Orientation.Horizontal)
            slider.setRange(0, SLIDER_STEPS)
            slider.setObjectName(key)
            self._ranges[param] = (lo, hi)
            slider.setValue(self._to_slider(param, values[param]))
            row = QWidget()
            rl = QHBoxLayout(row)
            rl.setContentsMargins(0, 0, 0, 0)
            rl.addWidget(slider, 1)
            rl.addWidget(spin)
            self.form.addRow(label, row)
            spin.valueChanged.connect(lambda v, k=key: self.edited.emit(k, float(v)))
            slider.valueChanged.connect(lambda s, k=key, p=param: self.edited.emit(k, self._from_slider(p, s)))
            slider.sliderPressed.connect(lambda k=key: self.drag.emit(k, True))
            slider.sliderReleased.connect(lambda k=key: self.drag.emit(k, False))
            self.spins[param], self.sliders[param] = spin, slider
        self.rules_edit.setText(rules)
        self.rules_form.show_rules(rules)
        self.fold_label.setText("")

    def show_values(self, values: dict, rules: str | None = None) -> None:
        for param, v in values.items():
            spin, slider = self.spins.get(param), self.sliders.get(param)
            if spin is None:
                continue
            for w, x in ((spin, v), (slider, self._to_slider(param, v))):
                if w.value() != x:
                    w.blockSignals(True)
                    w.setValue(x)
                    w.blockSignals(False)
        if rules is not None and self.rules_edit.text() != rules:
            self.rules_edit.setText(rules)
            self.rules_form.show_rules(rules)
        self.rules_form.show_rules(rules)
        self.fold_label.setText("")

    def _to_slider(self, param: str, v: float) -> int:
        lo, hi = self._ranges[param]
        return int(round((min(max(v, lo), hi) - lo) / (hi - lo) * SLIDER_STEPS))

    def _from_slider(self, param: str, s: int) -> float:
        lo, hi = self._ranges[param]
        return round(lo + (hi - lo) * s / SLIDER_STEPS, 3)
