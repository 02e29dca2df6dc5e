"""The editor project file: versioned JSON naming the face, the rig, the user library and the pose.

No Qt here. Paths are stored relative to the project file when they lie beside it, so a project
folder can be moved. `extras` is the seam for other parts of the editor (the sequence/timeline
part stores its data under its own key); it round-trips untouched, and must be JSON-serialisable.

Schema (version 1)::

    {"format": "fba-studio-project", "version": 1,
     "face": null | "path", "rig": null | "path", "library": null | "path",
     "pose": {"faps": {name: value}, "viseme": {...}, "expression": {...}},
     "extras": {...}}

`null` means the default face / default rig / no user library.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from codec.atomic import atomic_write
from editor.pose import PoseState
from muscles.versioned import declare, read_json

PROJECT_FILE = declare("fba-studio-project", 1, title="project")
FORMAT, VERSION = PROJECT_FILE.name, PROJECT_FILE.version
SUFFIX = ".fbaproj"


class ProjectError(ValueError):
    """A project file that cannot be read; the message names the file and the field."""


@dataclass
class Project:
    """What a project file holds, plus where it was last saved and whether it has unsaved edits."""

    face: str | None = None
    rig: str | None = None
    library: str | None = None
    pose: PoseState = field(default_factory=PoseState.neutral)
    extras: dict = field(default_factory=dict)
    path: Path | None = None

    @property
    def title(self) -> str:
        return self.path.stem if self.path else "untitled"

    def to_json(self) -> dict:
        base = self.path.parent if self.path else None
        return {
            "format": FORMAT,
            "version": VERSION,
            "face": _rel(self.face, base),
            "rig": _rel(self.rig, base),
            "library": _rel(self.library, base),
            "pose": self.pose.to_json(),
            "extras": self.extras,
        }

    def save(self, path: "str | os.PathLike[str] | None" = None) -> Path:
        """Write atomically (to `path`, or where it was last saved); returns the path."""
        if path is not None:
            # make the stored paths absolute first, then relative to the new folder
            self.face, self.rig, self.library = (_abs(p, self.path) for p in (self.face, self.rig, self.library))
            self.path = Path(path)
        if self.path is None:
            raise ProjectError("project has never been saved: give a path")
        text = json.dumps(self.to_json(), indent=2, sort_keys=False)
        atomic_write(self.path, text + "\n")
        return self.path


def load_project(path: "str | os.PathLike[str]") -> Project:
    """Read and validate a project file; ProjectError names the file and the field at fault."""
    p = Path(path)
    return project_from_json(read_json(p, ProjectError, "project file"), p)


def project_from_json(data: object, path: Path) -> Project:
    PROJECT_FILE.check(data, str(path), ProjectError)
    known = {"format", "version", "face", "rig", "library", "pose", "extras"}
    unknown = set(data) - known
    if unknown:
        raise ProjectError(f"{path}: unknown field(s) {', '.join(sorted(unknown))}")
    refs = {}
    for key in ("face", "rig", "library"):
        v = data.get(key)
        if v is not None and not isinstance(v, str):
            raise ProjectError(f"{path}: '{key}' must be a path string or null, got {v!r}")
        refs[key] = None if v is None else _abs(v, path)
    try:
        pose = PoseState.from_json(data.get("pose", {}), "pose")
    except ValueError as e:
        raise ProjectError(f"{path}: {e}") from None
    extras = data.get("extras", {})
    if not isinstance(extras, dict):
        raise ProjectError(f"{path}: 'extras' must be an object")
    return Project(refs["face"], refs["rig"], refs["library"], pose, extras, path)


def _rel(p: str | None, base: Path | None) -> str | None:
    from muscles.faces.fetch import KITS  # noqa: PLC0415

    if p is None or p in KITS:
        return p
    if base is not None:
        try:
            return str(Path(p).resolve().relative_to(base.resolve()))
        except ValueError:
            pass
    return str(p)


def _abs(p: str | None, project_path: Path | None) -> str | None:
    from muscles.faces.fetch import KITS  # noqa: PLC0415

    if p is None or os.path.isabs(p) or project_path is None or p in KITS:  # a face by name stays a name
        return p
    return str(project_path.parent / p)
