"""The main window's muscle tuning: selecting and editing muscles, their overlays and the weight heat map.

Why a mixin: the window's seams (``select_muscle``, ``edit_muscle``, ``set_overlay`` ...) stay methods of the
window, as scripts and tests use them, while this part of it reads on its own.
"""

from __future__ import annotations

import numpy as np

from editor.commands import ValueCommand
from editor.tuning import TuningError


class RadiusDrag:
    """Shift + drag in the view sets the selected parallel muscle's R to the pointer's distance from its
    control point (measured on the plane through the point facing the camera); one drag is one undo step."""

    def __init__(self, window) -> None:  # the MainWindow
        self.window = window
        self.key: str | None = None
        self.centre: np.ndarray | None = None

    def begin(self, x: int, y: int) -> bool:
        w = self.window
        name = w.selected_muscle
        if not name or not w.overlays.visible["regions"] or w.rig.muscle(name).kind != "parallel":
            return False
        m = w.rig.muscle(name)
        self.centre = w.rig.fp_position(m.point, w.face.points)
        self.key = f"muscle:{name}:radius"
        w.drags.start(self.key)
        return True

    def move(self, x: int, y: int) -> None:
        p = self.window.viewport.display_to_world(x, y, self.centre)
        r = round(float(np.linalg.norm(p - self.centre)), 3)
        if r > 0.5:
            self.window.edit_muscle(self.key, r)

    def end(self) -> None:
        self.window.drags.stop(self.key)
        self.key = None


def fold_report(window, name: str) -> str:
    """What folds when the muscle's FAPs go to the ends of their fold-free range ("" if nothing)."""
    from muscles.faces.check import FaceChecker  # noqa: PLC0415

    d = window.deformer
    checker = getattr(window, "_fold_checker", None)
    if checker is None or checker.deformer is not d:
        checker = window._fold_checker = FaceChecker(d)
    worst = (0, None, 0)
    fold_free = getattr(window.rig, "fold_free", {}) or {}
    for n in window.rig.muscle(name).all_faps():
        lo, hi = fold_free.get(n, (0, 0))
        for v in (lo, hi):
            if not v:
                continue
            faps = np.zeros(68)
            faps[n - 1] = v
            flips = checker.flipped(d.deform(faps))[0]
            if flips > worst[0]:
                worst = (flips, n, v)
    if not worst[0]:
        return ""
    flips, n, v = worst
    from codec.faps import FAPS  # noqa: PLC0415

    return (f"⚠ folds the face: {flips} skin triangles flip at {FAPS[n - 1].name} = {v} (inside its fold-free range "
            "as measured with the rig loaded); a smaller R or a fade rule may help")


class MuscleActions:
    """Muscle tuning of `MainWindow` (a mixin: it uses the window's scene, rig, panels and overlays)."""

    def _slider_ranges(self, name: str) -> dict[str, tuple[float, float]]:
        """Slider spans around the muscle's parameters as loaded (the spin boxes go further)."""
        t = self.tuning
        out = {}
        for p, (_label, low, high) in t.params(name).items():
            v = t.get(name, p)
            if p.startswith("centre_"):
                out[p] = (v - 20.0, v + 20.0)
            elif p == "angle":
                out[p] = (-np.pi / 2, np.pi / 2)
            elif p == "outer_ratio":
                out[p] = (1.05, max(6.0, 2 * v))
            else:
                out[p] = (max(low, 0.1 * v), min(high, 3.0 * v))
        return out

    def check_folds(self, name: str | None = None) -> str:
        """Flag the selected muscle if it folds the face: each of its FAPs at the ends of its fold-free range
        (measured with the rig as loaded) must flip no skin triangle (`muscles.faces.check`); an R made larger
        since may. The text is shown under the muscle's parameters ("" when it does not fold)."""
        name = name or self.selected_muscle
        text = ""
        if name:
            try:
                text = fold_report(self, name)
            except (AttributeError, KeyError, ValueError):  # a deformer the checker cannot read (a photo)
                text = ""
        self.muscle_panel.fold_label.setText(text)
        return text

    def select_muscle(self, name: str | None) -> None:
        """Select a muscle: its parameters fill the panel, its overlay is highlighted, the heat map shows it."""
        self.selected_muscle = name
        self.overlays.select(name)
        if name:
            t = self.tuning
            m = t.muscle(name)
            params = t.params(name)
            self.muscle_panel.show_muscle(name, m.kind, m.all_faps(), params, {p: t.get(name, p) for p in params},
                                          t.rules_text(name), self._muscle_ranges.get(name, {}))
            self.set_heat_source("muscle", name)
            self._fold_timer.start()
        else:
            self.viewport.render()

    def edit_muscle(self, key: str, value) -> None:
        """Apply a muscle parameter edit (`muscle:<name>:<param>`) through the undo stack."""
        _, name, param = key.split(":", 2)
        before = self.tuning.get(name, param)
        if float(value) == before:
            return

        def setter(v, name=name, param=param):
            self.tuning.set(name, param, v)

        try:
            self.tuning.set(name, param, value)
        except TuningError as e:
            self.error(str(e))
            return
        # the value is set already: the command's first redo sets the same value again (a no-op)
        self.undo_stack.push(ValueCommand(setter, before, float(value), f"set {name} {param} = {float(value):g}",
                                          key, self.drags.token(key)))

    def edit_rules(self, name: str, text: str) -> None:
        before = self.tuning.rules_text(name)
        try:
            self.tuning.set_rules_text(name, text)
        except TuningError as e:
            self.error(str(e))
            return
        after = self.tuning.rules_text(name)
        if after != before:
            self.undo_stack.push(ValueCommand(lambda t, n=name: self.tuning.set_rules_text(n, t), before, after,
                                              f"set {name} rules", f"rules:{name}", None))

    def _on_muscle_changed(self, name: str) -> None:
        self.rig_modified = True
        self.overlays.update_muscle(name)
        if self.heat_source == ("muscle", name) or (self.heat_source and self.heat_source[0] == "fap"):
            self._update_heat_map()
        if name == self.selected_muscle:
            t = self.tuning
            self.muscle_panel.show_values({p: t.get(name, p) for p in t.params(name)}, t.rules_text(name))
            self._fold_timer.start()  # once the edits pause (a slider drag sends many)
        self.refresh()
