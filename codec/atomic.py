"""Atomic file writes: a temporary file in the same folder, then a rename. A crash or a
cancelled export never leaves a half-written file under the target name."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write(path: "str | os.PathLike[str]", data: "bytes | str") -> None:
    p = Path(path)
    raw = data.encode() if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=p.parent if str(p.parent) else ".")
    try:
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
