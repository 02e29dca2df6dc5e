"""Atomic file writes: a temporary file in the same folder, then a rename. A crash or a
cancelled export never leaves a half-written file under the target name."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _target_mode(p: Path) -> int:
    """The mode a plain open() would give: the existing file's, else 0o666 less the umask.
    (mkstemp creates 0o600 files, which would make saved assets unreadable to others.)"""
    try:
        return p.stat().st_mode & 0o777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write(path: "str | os.PathLike[str]", data: "bytes | str") -> None:
    p = Path(path)
    raw = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent if str(p.parent) else ".")
    try:
        os.fchmod(fd, _target_mode(p))
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
