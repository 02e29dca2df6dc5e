"""Muscles tab ▸ "Fit to reference shape…": how close the rig comes to a scanned shape, and a rig tuned to it.

The dialog reads a target OBJ (the face's vertices in the face's order), fits the FAPs with the window's
deformer (`muscles.fidelity.fit`), poses the face at the fit and shows the remaining error per vertex in the
heat map. A fit that must hold the face together takes seconds (about 10 s for the ICT head's jawOpen): it runs
under a progress dialog whose Cancel leaves the dialog, the face and the undo stack as they were. "Tune muscles"
runs `muscles.fidelity.tune` on a copy of the rig and shows the residual after; "Apply" sets the tuned sizes
through the window's `edit_muscle` and poses the refit: one undo step. `install(window)` adds the button under
the muscle panel (its layout only, so the panel itself knows nothing of fitting).
"""

from __future__ import annotations

import textwrap
import time
from pathlib import Path

import numpy as np
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QApplication,
    QDialog,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QProgressDialog,
    QPushButton,
    QVBoxLayout,
)

from codec.errors import FbaError
from codec.faps import FAPS
from editor.pose import PoseState

BUTTON_TEXT = "Fit to reference shape…"
TUNE_BUDGET_S = 120.0
#: A fit reports every pose (~2 ms apart on the ICT head): the progress label is redrawn at most this often (s).
REDRAW_S = 0.05


class _Cancelled(Exception):
    pass


def install(window) -> QPushButton:
    """Add the "Fit to reference shape…" button at the bottom of the Muscles tab."""
    button = QPushButton(BUTTON_TEXT)
    button.setObjectName("fit_reference_shape")
    button.setToolTip("fit the FAPs to a scanned shape (OBJ, this face's vertex order); tune the muscles to it")
    button.clicked.connect(lambda: open_fit_dialog(window))
    window.muscle_panel.layout().addWidget(button)
    return button


def open_fit_dialog(window, path: "str | None" = None) -> "FitDialog | None":
    if path is None:
        path, _ = QFileDialog.getOpenFileName(window, "Reference shape", "", "OBJ mesh (*.obj);;All files (*)")
        if not path:
            return None
    dialog = FitDialog(window)
    dialog.show()
    dialog.load(path)
    return dialog


def _describe(res) -> str:
    text = f"relative {res.relative:.3f}, rms {res.rms_mm:.2f} mm over {int(res.moved.sum())} moved skin vertices"
    if res.held:  # the closest pose would fold the face: say which FAPs the fit held back
        text += f"<br>held back so that the face does not fold: {', '.join(res.held)}"
    return text


class FitDialog(QDialog):
    def __init__(self, window) -> None:
        super().__init__(window)
        self.window_ = window
        self.setWindowTitle("Fit to reference shape")
        self.target: np.ndarray | None = None
        self.name = ""
        self.before = self.after = None
        self.tuner = None
        lay = QVBoxLayout(self)
        self.path_label = QLabel("no shape")
        choose = QPushButton("Choose…")
        choose.clicked.connect(self._choose)
        row = QHBoxLayout()
        row.addWidget(self.path_label, 1)
        row.addWidget(choose)
        lay.addLayout(row)
        self.before_label = QLabel("")
        self.after_label = QLabel("")
        self.note_label = QLabel("")  # what became of the last request (a cancelled fit)
        for w in (self.before_label, self.after_label, self.note_label):
            w.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
            lay.addWidget(w)
        self.tune_button = QPushButton("Tune muscles to it")
        self.apply_button = QPushButton("Apply tuned sizes")
        self.show_button = QPushButton("Show fit and error")
        close = QPushButton("Close")
        row = QHBoxLayout()
        for b in (self.show_button, self.tune_button, self.apply_button, close):
            row.addWidget(b)
        lay.addLayout(row)
        self.tune_button.clicked.connect(self.tune)
        self.apply_button.clicked.connect(self.apply)
        self.show_button.clicked.connect(lambda: self.before is not None and self.show_result(self.before))
        close.clicked.connect(self.close)
        self._enable()

    def _enable(self) -> None:
        self.tune_button.setEnabled(self.target is not None)
        self.show_button.setEnabled(self.before is not None)
        self.apply_button.setEnabled(self.tuner is not None)

    def _choose(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Reference shape", "", "OBJ mesh (*.obj);;All files (*)")
        if path:
            self.load(path)

    def load(self, path: str) -> bool:
        """Read and fit a target; the face shows the fit and the heat map its error. False (and a message) if bad
        or cancelled; a cancelled fit keeps the shape shown before, its fit and its tuning."""
        from muscles.fidelity.fit import load_target  # noqa: PLC0415

        w = self.window_
        self.note_label.setText("")
        name = Path(path).stem
        try:
            target = load_target(path, w.face)
            before = self._fit(target, name)
        except FbaError as e:
            self.path_label.setText(Path(path).name)
            self.target = self.before = self.tuner = self.after = None
            self.before_label.setText(f"<span style='color:#b00'>{e}</span>")
            self.after_label.setText("")
            self._enable()
            return False
        except _Cancelled:
            self.note_label.setText(f"fitting {name} cancelled: the face is as it was")
            return False
        self.path_label.setText(Path(path).name)
        self.target, self.name, self.before = target, name, before
        self.tuner, self.after = None, None
        self.after_label.setText("")
        self.before_label.setText(f"this rig: {_describe(self.before)}")
        self.show_result(self.before)
        self._enable()
        return True

    def _fit(self, target: np.ndarray, name: str):
        """The window's rig fitted to ``target``, under a progress dialog saying what the fit does (a target whose
        closest pose folds takes seconds to hold back); Cancel raises `_Cancelled` out of the fit."""
        from muscles.fidelity.fit import Fitter  # noqa: PLC0415

        progress, poll = self._progress(f"Fitting {name}…")
        try:
            return Fitter(self.window_.deformer).fit(target, progress=lambda step: poll(f"Fitting {name}…\n{step}"))
        finally:
            progress.close()
            progress.deleteLater()

    def _progress(self, text: str):
        """A window-modal busy dialog with Cancel, shown once the work has taken 0.3 s, and ``poll(text, force=False)``
        for the work to call: it redraws the label (at most every `REDRAW_S` unless forced), lets the window
        repaint, and raises `_Cancelled` once Cancel is pressed."""
        progress = QProgressDialog(text, "Cancel", 0, 0, self)
        progress.setWindowTitle(self.windowTitle())
        progress.setWindowModality(Qt.WindowModality.WindowModal)
        progress.setMinimumDuration(300)
        progress.setMinimumWidth(560)
        label = QLabel(text)
        label.setAlignment(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignVCenter)  # status lines read leftwards
        progress.setLabel(label)
        progress.setValue(0)  # starts the 0.3 s timer: a dialog never given a value shows after 4 s
        drawn = [float("-inf")]

        def poll(text: str, force: bool = False) -> None:
            now = time.monotonic()
            if force or now - drawn[0] >= REDRAW_S:
                drawn[0] = now  # wrapped here: the dialog grows to fit the label, a word-wrapping one clips
                progress.setLabelText("\n".join(textwrap.fill(line, 90, subsequent_indent="    ")
                                                 for line in text.splitlines()))  # fmt: skip
                QApplication.processEvents()
            if progress.wasCanceled():
                raise _Cancelled

        return progress, poll

    def show_result(self, res) -> None:
        """Pose the face at the fitted FAPs and put the remaining error (mm per vertex) in the heat map."""
        w = self.window_
        values = [0, 0] + [int(round(min(max(v, f.accepted_range[0]), f.accepted_range[1])))
                           for v, f in zip(res.faps[2:], FAPS[2:])]  # fmt: skip
        state = w.pose.state()
        w.push_pose(PoseState(tuple(values), state.viseme, state.expression), f"fit to {self.name}")
        w.heat_source = None  # the heat map now shows the fit's error, until a FAP or muscle is selected
        w.viewport.set_weights(res.error)
        w.viewport.show_heat_map(True)
        w.statusBar().showMessage(f"heat map: fit error, red = {float(res.error.max()):.1f} mm", 15000)
        w.viewport.render()

    def tune(self, budget_s: float = TUNE_BUDGET_S) -> None:
        """Tune a copy of the rig to this shape (the window's rig changes only on Apply)."""
        from muscles.fidelity.tune import Tuner  # noqa: PLC0415

        if self.target is None:
            return
        w = self.window_
        progress, poll = self._progress("Tuning muscle sizes…")

        def tick(knob, best) -> None:
            poll(f"Tuning muscle sizes… {knob.label}: relative {best:.3f}", force=True)

        def fitting(step) -> None:  # the full fits before and after the search (seconds each on the ICT head)
            poll(f"Tuning muscle sizes… fitting {self.name}\n{step}")

        tuner = Tuner(w.face, w.rig, {self.name: self.target})
        try:
            after = tuner.run(budget_s=budget_s, progress=tick, fit_progress=fitting).end[self.name]
        except _Cancelled:
            self.after_label.setText("tuning cancelled")
            return
        finally:
            progress.close()
            progress.deleteLater()
        self.tuner, self.after = tuner, after
        moved = [f"{label} ×{factor:.2f}" for label, factor in tuner_changes(tuner)]
        self.after_label.setText(f"tuned rig: {_describe(self.after)}" + (f"<br>{', '.join(moved)}" if moved else ""))
        self._enable()

    def apply(self) -> None:
        """Set the tuned sizes on the window's rig (one undo step), refit and show; a cancelled refit takes the
        sizes back and leaves no step on the stack."""
        if self.tuner is None:
            return
        w = self.window_
        stack, modified, start = w.undo_stack, w.rig_modified, w.undo_stack.index()
        self.note_label.setText("")
        stack.beginMacro(f"tune muscles to {self.name}")
        try:
            for name, param, value in tuned_values(self.tuner):
                w.edit_muscle(f"muscle:{name}:{param}", value)
            before = self._fit(self.target, self.name)
            self.show_result(before)
        except _Cancelled:
            stack.endMacro()
            if stack.index() > start:  # undone, then off the stack (a redo drops an obsolete command, undone)
                stack.undo()
                stack.command(stack.index()).setObsolete(True)
                stack.redo()
            w.rig_modified = modified
            self.note_label.setText("applying cancelled: the muscles are as they were")
            return
        except BaseException:
            stack.endMacro()
            raise
        stack.endMacro()
        self.before = before
        self.before_label.setText(f"this rig: {_describe(self.before)}")
        self.tuner = None
        self._enable()


def tuner_changes(tuner) -> list[tuple[str, float]]:
    return [(k.label, k.factor()) for k in tuner.knobs if k.moved]


def tuned_values(tuner) -> list[tuple[str, str, float]]:
    """(muscle, editor parameter, value) for every size the tuner changed."""
    out = []
    for k in tuner.knobs:
        if abs(k.log_factor) <= 1e-9:
            continue
        for name in k.muscles:
            m = tuner.rig.muscle(name)
            params = {"radius": ("radius",), "outer_ratio": ("outer_ratio",), "ellipse": ("a", "b")}[k.param]
            out += [(name, p, round(float(getattr(m, p)), 3)) for p in params]
    return out
