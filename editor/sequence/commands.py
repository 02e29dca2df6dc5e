"""QUndoCommand wrappers for the Qt-free sequence commands, so timeline edits share the window's one
undo stack with the pose and rig edits."""

from __future__ import annotations

from PySide6.QtGui import QUndoCommand, QUndoStack

from editor.sequence.model import Command


class SequenceUndoCommand(QUndoCommand):
    def __init__(self, cmd: Command) -> None:
        super().__init__(cmd.text)
        self.cmd = cmd

    def id(self) -> int:
        return self.cmd.merge_id

    def redo(self) -> None:
        self.cmd.redo()

    def undo(self) -> None:
        self.cmd.undo()

    def mergeWith(self, other: QUndoCommand) -> bool:  # noqa: N802 (Qt's name)
        if isinstance(other, SequenceUndoCommand) and self.cmd.can_merge(other.cmd):
            self.cmd.merge(other.cmd)
            return True
        return False


def push(stack: QUndoStack, cmd: Command) -> None:
    """Apply ``cmd`` through the undo stack (QUndoStack.push runs its redo once)."""
    stack.push(SequenceUndoCommand(cmd))
