"""The FAP panel: the 66 low-level FAPs (3..68) in their groups, one slider row each.

The panel only shows and requests: edits leave as `edited(key, value)` with key `fap:<number>`,
slider drags are bracketed by `drag(key, True/False)` so the window can merge a drag into one undo
step, and resets leave as `reset(list of numbers)`. `show_pose` writes values back without
re-emitting. FAPs 1 and 2 (viseme, expression) have their own panel (`highlevel_panel.py`).
"""

from __future__ import annotations

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QCheckBox,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QScrollArea,
    QSpinBox,
    QToolButton,
    QVBoxLayout,
    QWidget,
)
from superqt import QCollapsible

from codec.faps import GROUPS, Fap, twin
from codec.fdp import feature_point
from editor.panels.fap_filter import fap_matches
from editor.panels.fap_slider import FapSlider

UNIT_TEXT = {"ES": "ES", "ENS": "ENS", "MNS": "MNS", "MW": "MW", "IRISD": "IRISD", "AU": "AU"}


def fap_tooltip(f: Fap) -> str:
    """Description, unit, direction, range and the feature point the FAP moves."""
    lines = [f"<b>{f.number} {f.name}</b>", f.description]
    if f.feature_point:
        try:
            fp = feature_point(f.feature_point).description
        except KeyError:
            fp = ""
        lines.append(f"moves feature point <b>{f.feature_point}</b> {fp}".rstrip())
    kind = "unidirectional" if not f.bidirectional else "bidirectional"
    lines.append(f"unit {f.unit}, +{f.direction_name}, {kind}, range {f.min_value}..{f.max_value}"
                 + (" (accepted: {}..{})".format(*f.accepted_range)
                    if f.accepted_range != (f.min_value, f.max_value) else ""))
    if twin(f.number):
        lines.append(f"left/right twin: FAP {twin(f.number)}")
    if f.notes:
        lines.append(f"<i>{f.notes}</i>")
    lines.append("click the name to show the FAP's weights in the heat map (View menu)")
    return "<br>".join(lines)


class FapRow(QWidget):
    """One FAP: name label, slider, numeric field, reset button, high-level contribution label."""

    def __init__(self, f: Fap, panel: "FapPanel") -> None:
        super().__init__()
        self.fap = f
        self.key = f"fap:{f.number}"
        lay = QHBoxLayout(self)
        lay.setContentsMargins(2, 0, 2, 0)
        lay.setSpacing(4)
        self._shown: tuple[int, int] | None = None  # (value, contribution) last shown
        self.label = QLabel(f"{f.number:>2} {f.name}")  # the unit is in the tooltip: the column is narrow
        self.slider = FapSlider(f.accepted_range)
        self.slider.setObjectName(self.key)
        self.slider.setMinimumWidth(60)
        self.spin = QSpinBox()
        self.spin.setRange(*f.accepted_range)
        self.spin.setKeyboardTracking(False)
        self.spin.setMinimumWidth(56)
        self.spin.setButtonSymbols(QSpinBox.ButtonSymbols.NoButtons)
        self.spin.setAccessibleName(f"{f.name} value")
        self.reset_button = QToolButton()
        self.reset_button.setText("↺")
        self.reset_button.setToolTip(f"reset {f.name} to 0")
        self.contribution = QLabel("")
        self.contribution.setFixedWidth(34)
        self.contribution.setStyleSheet("color:#d08020")
        for w in (self.label, self.slider, self.spin):
            w.setToolTip(fap_tooltip(f))
        lay.addWidget(self.label)
        lay.addWidget(self.slider, 1)
        lay.addWidget(self.spin)
        lay.addWidget(self.reset_button)
        lay.addWidget(self.contribution)
        self.slider.valueChanged.connect(lambda v: panel.edited.emit(self.key, int(v)))
        self.slider.sliderPressed.connect(lambda: panel.drag.emit(self.key, True))
        self.slider.sliderReleased.connect(lambda: panel.drag.emit(self.key, False))
        self.spin.valueChanged.connect(lambda v: panel.edited.emit(self.key, int(v)))
        self.reset_button.clicked.connect(lambda: panel.reset.emit([f.number]))
        self.label.mousePressEvent = lambda _e: panel.selected.emit(f.number)  # the heat map shows this FAP

    def show_value(self, value: int, contribution: int = 0) -> None:
        if (value, contribution) == self._shown:  # every frame shows all 66 rows: most are unchanged
            return
        self._shown = (value, contribution)
        for w in (self.slider, self.spin):
            if w.value() != value:
                w.blockSignals(True)
                w.setValue(int(value))
                w.blockSignals(False)
        beyond = self.slider.beyond(int(value))
        if beyond != bool(self.spin.property("beyond")):
            self.spin.setProperty("beyond", beyond)
            self.spin.setStyleSheet("background:#f6c8c0" if beyond else "")
            self.spin.setToolTip(f"{value} is beyond {self.fap.name}'s fold-free range "
                                 f"{self.slider.fold_free[0]}..{self.slider.fold_free[1]}: the face may fold"
                                 if beyond else fap_tooltip(self.fap))
        self.slider.update()
        text = f"{contribution:+d}" if contribution else ""
        if self.contribution.text() != text:
            self.contribution.setText(text)
            self.contribution.setToolTip(
                f"the viseme/expression, or for a lip FAP at 0 its inner/outer counterpart, add {contribution:+d} to "
                f"{self.fap.name}" if contribution else ""
            )


class FapPanel(QWidget):
    edited = Signal(str, object)
    drag = Signal(str, bool)
    reset = Signal(list)
    selected = Signal(int)
    mirror_toggled = Signal(bool)

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        outer = QVBoxLayout(self)
        outer.setContentsMargins(4, 4, 4, 4)
        top = QHBoxLayout()
        self.filter_box = QLineEdit()
        self.filter_box.setPlaceholderText("filter: name, number or feature point (e.g. jaw, 31, 2.1)")
        self.filter_box.setClearButtonEnabled(True)
        self.mirror_box = QCheckBox("link L/R")
        self.mirror_box.setToolTip("mirror a left FAP onto its right twin, and back")
        self.full_box = QCheckBox("full")
        self.full_box.setToolTip("sliders over the standard's full range (hatched red: beyond the fold-free "
                                 "range, where the face may fold); off: the fold-free range. Shift + drag: "
                                 "fine; wheel: one step, Shift + wheel: one unit; type any value in the field")
        top.addWidget(self.filter_box, 1)
        top.addWidget(self.mirror_box)
        top.addWidget(self.full_box)
        outer.addLayout(top)
        self.rows: dict[int, FapRow] = {}
        self.sections: dict[int, QCollapsible] = {}
        self.group_resets: dict[int, QPushButton] = {}
        body = QWidget()
        lay = QVBoxLayout(body)
        lay.setContentsMargins(0, 0, 0, 0)
        lay.setSpacing(0)
        for g in GROUPS[1:]:
            sec = QCollapsible(f"{g.number}  {g.title}  ({g.first}–{g.last})")
            sec.setDuration(0)
            btn = QPushButton(f"reset group {g.number}")
            btn.setFlat(True)
            btn.clicked.connect(lambda _=False, g=g: self.reset.emit([f.number for f in g.faps]))
            sec.addWidget(btn)
            self.group_resets[g.number] = btn
            group_rows = []
            for f in g.faps:
                row = FapRow(f, self)
                self.rows[f.number] = row
                group_rows.append(row)
                sec.addWidget(row)
            width = max(r.label.sizeHint().width() for r in group_rows)
            for r in group_rows:  # the sliders of a group line up
                r.label.setFixedWidth(width)
            if g.number == 2:
                sec.expand(animate=False)
            self.sections[g.number] = sec
            lay.addWidget(sec)
        lay.addStretch(1)
        scroll = QScrollArea()
        scroll.setWidgetResizable(True)
        scroll.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
        scroll.setWidget(body)
        self.scroll = scroll
        outer.addWidget(scroll, 1)
        self.fold_free: dict[int, tuple[int, int]] = {}
        self.full_box.toggled.connect(lambda _on: self.set_spans(self.fold_free))
        self.filter_box.textChanged.connect(self.set_filter)
        self.mirror_box.toggled.connect(self.mirror_toggled.emit)

    def set_filter(self, text: str) -> None:
        """Show only the rows the text selects; sections with a match open, the others hide."""
        if self.filter_box.text() != text:
            self.filter_box.setText(text)  # re-enters through textChanged
            return
        for g, sec in self.sections.items():
            any_shown = False
            for f in GROUPS[g - 1].faps:
                shown = fap_matches(f, text)
                self.rows[f.number].setVisible(shown)
                any_shown |= shown
            sec.setVisible(any_shown)
            if text.strip() and any_shown and not sec.isExpanded():
                sec.expand(animate=False)

    def set_spans(self, fold_free: dict[int, tuple[int, int]]) -> None:
        """The sliders span each FAP's fold-free range (the rig's, FAP number -> (lo, hi)), or the full
        range when the "full" box is checked or the FAP has none."""
        self.fold_free = dict(fold_free or {})
        for n, row in self.rows.items():
            row.slider.set_span(self.fold_free.get(n), self.full_box.isChecked())
            contribution = row._shown[1] if row._shown else 0
            row._shown = None  # the new span may have clamped the slider and changes what is beyond it
            row.show_value(row.spin.value(), contribution)

    def visible_faps(self) -> list[int]:
        return [n for n, r in self.rows.items() if not r.isHidden() and not self.sections[r.fap.group].isHidden()]

    def show_pose(self, values, contributions=None) -> None:
        for n, row in self.rows.items():
            c = 0 if contributions is None else int(contributions[n - 1])
            row.show_value(int(values[n - 1]), c)

    def expand(self, group: int) -> None:
        self.sections[group].expand(animate=False)
