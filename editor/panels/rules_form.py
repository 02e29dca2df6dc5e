"""A muscle's knowledge rules as a form (one field per rule), instead of raw JSON.

Group lists are typed as names separated by commas (the face's groups are offered as completions);
per-group numbers as `group = value`; `hold` as `point = factor / mm`. The form writes the same JSON
the rig file holds, and the window applies it through `MuscleTuning.set_rules_text`, which the rig
itself validates: a misspelt group is refused with its name.
"""

from __future__ import annotations

import json

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import QCompleter, QDoubleSpinBox, QFormLayout, QLabel, QLineEdit, QPushButton, QWidget

LISTS = ("exclude", "follow", "only")
NUMBERS = ("attenuate", "fade")
HELP = {
    "exclude": "groups the muscle never moves",
    "follow": "groups that move rigidly with the control point",
    "only": "if set, the muscle moves these groups and nothing else",
    "attenuate": "group = factor (0..1): moved by that share",
    "fade": "group = mm: the weight falls to 0 over that distance towards the group",
    "hold": "feature point = factor / mm: near the point only that share of the motion",
    "midline": "mm (0: off): shares the midline with its mirror twin",
}


class RulesError(ValueError):
    pass


def rules_to_fields(rules: dict) -> dict[str, str]:
    """The form's texts for a rules dict (the rig's JSON)."""
    out = {k: ", ".join(rules.get(k, [])) for k in LISTS}
    for k in NUMBERS:
        out[k] = ", ".join(f"{g} = {v:g}" for g, v in rules.get(k, {}).items())
    out["hold"] = ", ".join(f"{p} = {f:g} / {r:g}" for p, (f, r) in rules.get("hold", {}).items())
    return out


def fields_to_rules(fields: dict[str, str], midline: float = 0.0) -> dict:
    """The rules dict for the form's texts; RulesError names the field and the item it cannot read."""
    rules: dict = {k: [x.strip() for x in fields.get(k, "").split(",") if x.strip()] for k in LISTS}
    for k in NUMBERS:
        rules[k] = {}
        for item in filter(None, (x.strip() for x in fields.get(k, "").split(","))):
            group, sep, value = item.partition("=")
            try:
                rules[k][group.strip()] = float(value)
            except ValueError:
                raise RulesError(f"{k}: {item!r} is not 'group = number'") from None
            if not sep or not group.strip():
                raise RulesError(f"{k}: {item!r} is not 'group = number'")
    rules["hold"] = {}
    for item in filter(None, (x.strip() for x in fields.get("hold", "").split(","))):
        point, _, rest = item.partition("=")
        factor, _, mm = rest.partition("/")
        try:
            rules["hold"][point.strip()] = [float(factor), float(mm)]
        except ValueError:
            raise RulesError(f"hold: {item!r} is not 'point = factor / mm'") from None
    if midline:
        rules["midline"] = float(midline)
    return rules


class RulesForm(QWidget):
    applied = Signal(str)  # the rules as JSON

    def __init__(self, parent=None) -> None:
        super().__init__(parent)
        form = QFormLayout(self)
        form.setContentsMargins(0, 0, 0, 0)
        self.edits: dict[str, QLineEdit] = {}
        for k in (*LISTS, *NUMBERS, "hold"):
            e = QLineEdit()
            e.setObjectName(f"rule:{k}")
            e.setToolTip(HELP[k])
            e.setPlaceholderText(HELP[k])
            e.returnPressed.connect(self.apply)
            form.addRow(k, e)
            self.edits[k] = e
        self.midline = QDoubleSpinBox()
        self.midline.setRange(0.0, 100.0)
        self.midline.setSuffix(" mm")
        self.midline.setToolTip(HELP["midline"])
        form.addRow("midline", self.midline)
        self.apply_button = QPushButton("apply rules")
        self.apply_button.clicked.connect(self.apply)
        self.error = QLabel("")
        self.error.setStyleSheet("color:#c03020")
        self.error.setWordWrap(True)
        form.addRow(self.apply_button, self.error)

    def set_groups(self, groups: list[str]) -> None:
        """Offer the face's groups (and feature points for hold) as completions of the last item."""
        for k in (*LISTS, *NUMBERS):
            c = QCompleter(sorted(groups), self)
            c.setCaseSensitivity(Qt.CaseSensitivity.CaseInsensitive)
            self.edits[k].setCompleter(c)

    def show_rules(self, text: str) -> None:
        rules = json.loads(text) if text else {}
        for k, v in rules_to_fields(rules).items():
            if self.edits[k].text() != v:
                self.edits[k].setText(v)
        self.midline.setValue(float(rules.get("midline", 0.0)))
        self.error.setText("")

    def rules_json(self) -> str:
        return json.dumps(fields_to_rules({k: e.text() for k, e in self.edits.items()}, self.midline.value()))

    def apply(self) -> None:
        try:
            text = self.rules_json()
        except RulesError as e:
            self.error.setText(str(e))
            return
        self.error.setText("")
        self.applied.emit(text)
