"""Edit ▸ "Reduce keys…": curve decimation of the timeline's keys with a tolerance the user chooses.

A captured or decoded stream opens with a key at every frame; animation tools let their users thin such
curves to the keys where they bend, with a tolerance and a live count before committing. The dialog shows
how many keys the current tolerances keep (recounted as they change) and, on OK, hands the choice back;
the controller applies it as one undo step (`editor.sequence.hooks`).
"""

from __future__ import annotations

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QDoubleSpinBox, QFormLayout, QLabel, QVBoxLayout

from muscles.keyframes import KeyTrack, reduce_keys

#: the tolerances a reduction starts with (what the offer on opening a dense stream uses)
DEFAULT_TOLERANCE, DEFAULT_RELATIVE = 1.0, 0.02


class ReduceKeysDialog(QDialog):
    """Tolerance in FAPU and as a share of each channel's spread; a live "N keys → M keys" count."""

    def __init__(self, track: KeyTrack, parent=None, tolerance: float = DEFAULT_TOLERANCE,
                 relative: float = DEFAULT_RELATIVE) -> None:  # fmt: skip
        super().__init__(parent)
        self.setWindowTitle("Reduce keys")
        self.track = track
        self.tolerance = QDoubleSpinBox(decimals=2, minimum=0.0, maximum=10000.0, singleStep=0.5, value=tolerance)
        self.tolerance.setSuffix(" FAPU")
        self.tolerance.setToolTip("Linear interpolation between the kept keys misses no channel by more than this "
                                  "(FAP units; angles count in 1e-5 rad)")  # fmt: skip
        self.relative = QDoubleSpinBox(decimals=1, minimum=0.0, maximum=50.0, singleStep=0.5, value=100 * relative)
        self.relative.setSuffix(" % of the channel's spread")
        self.relative.setToolTip("…or by this share of the channel's own range over the sequence, when that is more "
                                 "(captured streams carry noise)")  # fmt: skip
        self.count = QLabel()
        form = QFormLayout()
        form.addRow("Tolerance", self.tolerance)
        form.addRow("or", self.relative)
        form.addRow("Keys", self.count)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        self.ok = buttons.button(QDialogButtonBox.StandardButton.Ok)
        self.ok.setText("Reduce")
        layout = QVBoxLayout(self)
        layout.addLayout(form)
        layout.addWidget(QLabel("Undo brings every key back."))
        layout.addWidget(buttons)
        # recount once the user pauses (a long stream takes a moment), not at every keystroke
        self._recount = QTimer(self, singleShot=True, interval=150)
        self._recount.timeout.connect(self.update_count)
        self.tolerance.valueChanged.connect(self._recount.start)
        self.relative.valueChanged.connect(self._recount.start)
        self.kept = len(track)
        self.update_count()

    def values(self) -> tuple[float, float]:
        """(tolerance in FAPU, relative share 0..1) as chosen."""
        return float(self.tolerance.value()), float(self.relative.value()) / 100.0

    def update_count(self) -> None:
        self.kept = len(reduce_keys(self.track, *self.values()))
        before = len(self.track)
        self.count.setText(f"{before} → {self.kept}" + ("" if self.kept < before else " (nothing to remove)"))
        self.ok.setEnabled(self.kept < before)
