"""Undo commands: every edit in the window goes through one of these on the window's QUndoStack.

A command holds the state before and after, so undo restores the previous state exactly (the
mesh follows from the state). Consecutive edits with the same key merge while a slider drag is
open (`DragTracker`), so one drag is one undo step; a spin-box edit or a click is its own step.
"""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtGui import QUndoCommand

from editor.pose import PoseModel, PoseState

POSE_COMMAND_ID = 1001
VALUE_COMMAND_ID = 1002


class DragTracker:
    """Which key (`fap:3`, `viseme:blend`, `muscle:mouth.R`) has a slider held down right now."""

    def __init__(self) -> None:
        self.active: str | None = None
        self.generation = 0
        self.stopped: list[Callable[[str], None]] = []  # called with the key when a drag ends (auto-key)

    def start(self, key: str) -> None:
        self.active = key
        self.generation += 1

    def stop(self, key: str) -> None:
        if self.active == key:
            self.active = None
            self.generation += 1
            for f in self.stopped:
                f(key)

    def token(self, key: str) -> int | None:
        """A merge token: equal for edits of the same key within one drag, None outside a drag."""
        return self.generation if self.active == key else None


class PoseCommand(QUndoCommand):
    def __init__(self, pose: PoseModel, before: PoseState, after: PoseState, text: str, key: str,
                 token: int | None) -> None:
        super().__init__(text)
        self.pose, self.before, self.after, self.key, self.token = pose, before, after, key, token

    def id(self) -> int:
        return POSE_COMMAND_ID

    def redo(self) -> None:
        self.pose.restore(self.after)

    def undo(self) -> None:
        self.pose.restore(self.before)

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 (Qt's name)
        if not isinstance(other, PoseCommand) or self.token is None:
            return False
        if other.key != self.key or other.token != self.token:
            return False
        self.after = other.after
        self.setText(other.text())  # the label names the drag's last value, where it ends
        return True


class ValueCommand(QUndoCommand):
    """Set a value through a setter (muscle parameters, rules): before/after with the same merging rule."""

    def __init__(self, setter: Callable[[object], None], before: object, after: object, text: str, key: str,
                 token: int | None) -> None:
        super().__init__(text)
        self.setter, self.before, self.after, self.key, self.token = setter, before, after, key, token

    def id(self) -> int:
        return VALUE_COMMAND_ID

    def redo(self) -> None:
        self.setter(self.after)

    def undo(self) -> None:
        self.setter(self.before)

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802
        if not isinstance(other, ValueCommand) or self.token is None:
            return False
        if other.key != self.key or other.token != self.token:
            return False
        self.after = other.after
        self.setText(other.text())  # the label names the drag's last value, where it ends
        return True
