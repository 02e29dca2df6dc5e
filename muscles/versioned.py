"""One rule for the project's versioned files: a header naming the format and its version, checked on load.

Every file format the project defines starts with ``{"format": NAME, "version": N}`` (the face mesh, an
``.npz``, holds the same two fields as ``format`` and ``format_version``). Keyframe tracks and sequences once
spelt the first key ``schema``; files written that way still load. Each format is declared once, here in
`FORMATS` through `declare`, so a test can list them all and check that each goes through this module.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from codec.errors import FbaError

#: format name -> its declaration, filled by `declare` in the modules that own the formats
FORMATS: dict[str, Format] = {}


@dataclass(frozen=True)
class Format:
    """A versioned format: its name, the version this program writes, the oldest it still reads."""

    name: str
    version: int
    oldest: int = 1
    title: str = ""  # a word for messages ("recovery" -> "unsupported recovery version 7")

    def header(self) -> dict[str, Any]:
        """The first two fields of a file of this format, as written now."""
        return {"format": self.name, "version": self.version}

    def problem(self, data: Any) -> str | None:
        """What is wrong with the document's header, or None; the file's version is `version_of(data)`."""
        if not isinstance(data, dict):
            return f"expected a JSON object at the top level, got {type(data).__name__}"
        name = data.get("format", data.get("schema"))
        if name != self.name:
            return f"format: must be {self.name!r}, got {name!r}"
        v = data.get("version")
        if not isinstance(v, int) or isinstance(v, bool) or not self.oldest <= v <= self.version:
            reads = f"version {self.version}" if self.oldest == self.version else f"{self.oldest}..{self.version}"
            what = f"{self.title} version" if self.title else "version"
            return f"unsupported {what} {v!r} (this program reads {reads})"
        return None

    def check(self, data: Any, where: str, error: Callable[[str], Exception] = FbaError) -> int:
        """Raise ``error("WHERE: what is wrong")`` for a bad header; the file's version otherwise."""
        if (p := self.problem(data)) is not None:
            raise error(f"{where}: {p}")
        return int(data["version"])

    def read(self, path: "str | os.PathLike[str]", error: Callable[[str], Exception] = FbaError) -> dict[str, Any]:
        """Read a JSON file of this format (`read_json`), its header checked."""
        data = read_json(path, error)
        self.check(data, str(path), error)
        return data


def read_json(path: "str | os.PathLike[str]", error: Callable[[str], Exception] = FbaError, what: str = "file") -> Any:
    """The parsed JSON of a file: every reader's errors in one form, naming the file, and line:column for bad
    JSON (``what`` names the kind of file in "no such rig file")."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise error(f"{p}: no such {what}") from None
    except OSError as e:
        raise error(f"{p}: cannot read: {e.strerror or e}") from None
    except UnicodeDecodeError as e:
        raise error(f"{p}: not UTF-8 text (byte {e.start})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise error(f"{p}:{e.lineno}:{e.colno}: not valid JSON ({e.msg})") from None


def declare(name: str, version: int, oldest: int = 1, title: str = "") -> Format:
    """Declare a format (once, in the module that owns it)."""
    if name in FORMATS and FORMATS[name] != Format(name, version, oldest, title):
        raise ValueError(f"format {name!r} declared twice, differently")
    FORMATS[name] = Format(name, version, oldest, title)
    return FORMATS[name]
