"""The user's pose library: named poses (hand-crafted expressions) saved from the editor and loaded back.

Versioned JSON, validated on load with messages naming the file and the field; written atomically.
A pose is stored as `editor.pose.PoseState.to_json` (sparse low-level FAPs by name, plus the viseme
and expression fields), so a saved expression keeps the high-level settings it was made with.

Schema (version 1)::

    {"format": "fba-studio-poses", "version": 1, "poses": {"smirk": {"faps": {...}, "viseme": {...},
     "expression": {...}}, ...}}
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from codec.atomic import atomic_write
from editor.pose import PoseState
from muscles.versioned import declare, read_json

POSES_FILE = declare("fba-studio-poses", 1, title="pose library")
FORMAT, VERSION = POSES_FILE.name, POSES_FILE.version


class PoseLibraryError(ValueError):
    """A pose library file that cannot be used; the message names the file and the field."""


class PoseLibrary:
    def __init__(self, poses: dict[str, PoseState] | None = None, path: Path | None = None) -> None:
        self.poses: dict[str, PoseState] = dict(poses or {})
        self.path = path

    def names(self) -> list[str]:
        return sorted(self.poses)

    def add(self, name: str, pose: PoseState) -> None:
        name = name.strip()
        if not name:
            raise PoseLibraryError("a pose needs a name")
        self.poses[name] = pose

    def get(self, name: str) -> PoseState:
        try:
            return self.poses[name]
        except KeyError:
            raise KeyError(f"no pose named {name!r} in the library (has {', '.join(self.names()) or 'none'})") from None

    def to_json(self) -> dict:
        return {"format": FORMAT, "version": VERSION, "poses": {n: self.poses[n].to_json() for n in self.names()}}

    def save(self, path: "str | os.PathLike[str] | None" = None) -> Path:
        if path is not None:
            self.path = Path(path)
        if self.path is None:
            raise PoseLibraryError("the pose library has no file yet: give a path")
        atomic_write(self.path, json.dumps(self.to_json(), indent=1) + "\n")
        return self.path


def load_pose_library(path: "str | os.PathLike[str]") -> PoseLibrary:
    p = Path(path)
    data = read_json(p, PoseLibraryError, "pose library")
    POSES_FILE.check(data, str(p), PoseLibraryError)
    poses = data.get("poses", {})
    if not isinstance(poses, dict):
        raise PoseLibraryError(f"{p}: 'poses' must be an object of name -> pose")
    out = {}
    for name, d in poses.items():
        try:
            out[name] = PoseState.from_json(d, f"poses.{name}")
        except ValueError as e:
            raise PoseLibraryError(f"{p}: {e}") from None
    return PoseLibrary(out, p)
