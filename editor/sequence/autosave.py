"""Autosave and crash recovery: the project (pose, sequence, everything in the project file) is written
at an interval to a per-process recovery file; a clean exit deletes it, so a recovery file whose
process is gone means a crash, and the next start offers to bring the work back.

Why one file per process id: two editors running side by side must not take each other's live
autosave for a crash. Files are versioned JSON written atomically; a damaged one is reported and left
alone, never loaded half-way.

Environment (for scripts and the kill-and-restart test):
``FBA_STUDIO_RECOVERY_DIR`` where recovery files live (default: the application data folder),
``FBA_STUDIO_AUTOSAVE_SECONDS`` the interval (default 60), ``FBA_STUDIO_RECOVER`` = ``yes``/``no``
answers the recovery question without asking.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from PySide6.QtCore import QObject, QStandardPaths, QTimer

from codec.atomic import atomic_write
from muscles.versioned import declare

RECOVERY_FILE = declare("fba-studio-recovery", 1, title="recovery")
FORMAT, VERSION = RECOVERY_FILE.name, RECOVERY_FILE.version
DIR_ENV = "FBA_STUDIO_RECOVERY_DIR"
INTERVAL_ENV = "FBA_STUDIO_AUTOSAVE_SECONDS"
ANSWER_ENV = "FBA_STUDIO_RECOVER"
DEFAULT_INTERVAL = 60.0
RIG_SUFFIX = ".rig.json"


class RecoveryError(ValueError):
    """A recovery file that cannot be read; names the file and the field."""


def recovery_dir() -> Path:
    env = os.environ.get(DIR_ENV)
    if env:
        return Path(env)
    base = QStandardPaths.writableLocation(QStandardPaths.StandardLocation.AppDataLocation)
    return Path(base or Path.home() / ".fba-studio") / "recovery"


def autosave_interval() -> float:
    """Seconds between autosaves (``FBA_STUDIO_AUTOSAVE_SECONDS``, default 60)."""
    raw = os.environ.get(INTERVAL_ENV)
    if not raw:
        return DEFAULT_INTERVAL
    try:
        v = float(raw)
    except ValueError:
        raise RecoveryError(f"{INTERVAL_ENV}={raw!r}: expected a number of seconds") from None
    if v <= 0:
        raise RecoveryError(f"{INTERVAL_ENV}={raw!r}: must be positive")
    return v


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@dataclass(frozen=True)
class Recovery:
    path: Path
    pid: int
    saved_at: float
    project_path: str | None
    project: dict[str, Any]  # the project file's JSON (editor.project schema)


class RecoveryStore:
    """Recovery files in one folder, named ``autosave-<pid>.json``."""

    def __init__(self, folder: "Path | str | None" = None, pid: int | None = None) -> None:
        self.folder = Path(folder) if folder is not None else recovery_dir()
        self.pid = os.getpid() if pid is None else pid

    @property
    def path(self) -> Path:
        return self.folder / f"autosave-{self.pid}.json"

    @staticmethod
    def rig_path_of(path: Path) -> Path:
        """Where a recovery file keeps the tuned rig it refers to (a rig tuned but never saved has no file
        of its own, and the project file holds only a rig's path)."""
        return path.with_suffix(RIG_SUFFIX)

    def write_rig(self, rig) -> Path:
        from muscles.rig_file import save_rig  # noqa: PLC0415

        self.folder.mkdir(parents=True, exist_ok=True)
        target = self.rig_path_of(self.path)
        save_rig(rig, target)
        return target

    def write(self, project_json: dict[str, Any], project_path: str | None) -> Path:
        self.folder.mkdir(parents=True, exist_ok=True)
        data = {
            "format": FORMAT,
            "version": VERSION,
            "pid": self.pid,
            "saved_at": time.time(),
            "project_path": project_path,
            "project": project_json,
        }
        atomic_write(self.path, json.dumps(data) + "\n")
        return self.path

    def discard(self, path: "Path | None" = None) -> None:
        p = path or self.path
        for f in (p, self.rig_path_of(p)):
            try:
                f.unlink()
            except FileNotFoundError:
                pass

    @staticmethod
    def read(path: Path) -> Recovery:
        data = RECOVERY_FILE.read(path, RecoveryError)
        for key, kind in (("pid", int), ("saved_at", (int, float)), ("project", dict)):
            if not isinstance(data.get(key), kind):
                raise RecoveryError(f"{path}: field {key!r} is missing or of the wrong type")
        pp = data.get("project_path")
        if pp is not None and not isinstance(pp, str):
            raise RecoveryError(f"{path}: field 'project_path' must be a path or null")
        return Recovery(path, data["pid"], float(data["saved_at"]), pp, data["project"])

    def orphans(self) -> tuple[list[Recovery], list[str]]:
        """Recovery files left by processes that are gone (newest first), and messages for damaged ones."""
        found: list[Recovery] = []
        problems: list[str] = []
        if not self.folder.is_dir():
            return found, problems
        for p in self.folder.glob("autosave-*.json"):
            if p.name.endswith(RIG_SUFFIX):
                continue
            try:
                r = self.read(p)
            except RecoveryError as e:
                problems.append(str(e))
                continue
            if r.pid != self.pid and not _alive(r.pid):
                found.append(r)
        found.sort(key=lambda r: r.saved_at, reverse=True)
        return found, problems


class Autosaver(QObject):
    """Every ``interval`` seconds, asks ``snapshot()`` for the project JSON (None: nothing unsaved) and
    writes it when it differs from the last write; with nothing unsaved the recovery file is removed."""

    def __init__(
        self,
        store: RecoveryStore,
        snapshot: Callable[[], "tuple[dict[str, Any], str | None] | None"],
        interval: float | None = None,
        parent: QObject | None = None,
    ) -> None:
        super().__init__(parent)
        self.store = store
        self.snapshot = snapshot
        self.interval = autosave_interval() if interval is None else float(interval)
        self.timer = QTimer(self)
        self.timer.timeout.connect(self.save_now)
        self._last: str | None = None
        self.writes = 0

    def start(self) -> None:
        self.timer.start(max(1, int(self.interval * 1000)))

    def stop(self) -> None:
        self.timer.stop()

    def save_now(self) -> bool:
        snap = self.snapshot()
        if snap is None:
            self.clear()
            return False
        project_json, project_path = snap
        text = json.dumps(project_json, sort_keys=True)
        if text == self._last and self.store.path.exists():
            return False
        self.store.write(project_json, project_path)
        self._last = text
        self.writes += 1
        return True

    def clear(self) -> None:
        """Nothing unsaved any more (saved, or closed cleanly): remove this process's recovery file."""
        self.store.discard()
        self._last = None
