"""Atomic file writes: a temporary file in the same folder, then a rename. A crash or a
cancelled export never leaves a half-written file under the target name, and what is written
gets the mode a plain open() or mkdir() would give it (not mkstemp's 0600 / mkdtemp's 0700)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _target_mode(p: Path) -> int:
    """The mode a plain open() would give: the existing file's, else 0o666 less the umask.
    (mkstemp creates 0o600 files, which would make saved assets unreadable to others.)"""
    try:
        return p.stat().st_mode & 0o777
    except OSError:
        return 0o666 & ~_umask()


def folder_mode() -> int:
    """The mode a plain mkdir() gives a new folder: 0o777 less the umask (mkdtemp gives 0o700)."""
    return 0o777 & ~_umask()


def _folder_of(p: Path) -> Path:
    return p.parent if str(p.parent) else Path(".")


def _mkstemp(p: Path, suffix: str) -> tuple[int, str]:
    """mkstemp beside ``p``; a failure names ``p``, never the temporary name the user did not ask for."""
    try:
        return tempfile.mkstemp(prefix=f".{p.name}.", suffix=suffix, dir=_folder_of(p))
    except OSError as e:
        raise type(e)(e.errno, e.strerror, str(p)) from None


def atomic_write(path: "str | os.PathLike[str]", data: "bytes | str") -> None:
    """Write ``data`` (text as UTF-8) to ``path`` through `atomic_output`, synced to disk before the rename."""
    raw = data.encode() if isinstance(data, str) else data
    with atomic_output(path) as tmp, open(tmp, "wb") as fh:
        fh.write(raw)
        fh.flush()
        os.fsync(fh.fileno())


@contextmanager
def atomic_output(path: "str | os.PathLike[str]", suffix: str = ".tmp") -> Iterator[Path]:
    """A temporary file name beside ``path`` for writers that need a name (ffmpeg, VTK), renamed onto
    ``path`` with the user's normal mode when the block ends, removed when it raises (Ctrl-C included).
    ``suffix`` lets a writer that picks its format by extension see the right one (".tmp.vtp")."""
    p = Path(path)
    fd, tmp = _mkstemp(p, suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, _target_mode(p))
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def temp_folder(beside: "str | os.PathLike[str]") -> Path:
    """A new hidden folder beside ``beside`` (same file system, so its files can be renamed into place),
    with a plain mkdir()'s mode. The caller removes it."""
    p = Path(beside)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{p.name}.", suffix=".tmp", dir=_folder_of(p)))
    except OSError as e:
        raise type(e)(e.errno, e.strerror, str(p)) from None
    os.chmod(tmp, folder_mode())
    return tmp
