"""What every `fba` command shares: how much it says (-q/-v), `-` for stdin/stdout, and outputs checked first.

Results (`fba info`'s report, `face info --json`) go to stdout always. Status lines ("wrote ...") go to stdout
too, unless stdout carries the command's data (an output of `-`), then to stderr; -q silences them and the
progress bars, -v adds details. Warnings and errors always go to stderr.

Outputs are checked before any work (its type, its folder, that it is not also an input), so a command never
computes for seconds and then fails on the output name, and never writes over its own input.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable
from pathlib import Path

from codec.errors import FbaError

STDIO = "-"

#: -1 with -q, 0 by default, 1+ with -v; set by muscles.cli.main for each run.
level = 0
#: True while stdout carries the command's data (an output of `-`).
data_on_stdout = False


class UsageError(ValueError):
    """The command line itself is wrong (exit 2, like argparse's own errors)."""


class OutputError(FbaError):
    """An output cannot be written where it was asked for (checked before any work)."""


def say(msg: str) -> None:
    """A status line; silenced by -q."""
    if level >= 0:
        print(msg, file=sys.stderr if data_on_stdout else sys.stdout)


def detail(msg: str) -> None:
    """A line only -v shows."""
    if level >= 1:
        print(msg, file=sys.stderr)


def warn(msg: str) -> None:
    print(msg, file=sys.stderr)


def progress_bar(label: str) -> Callable[[int, int], None] | None:
    """A one-line progress bar on stderr (None with -q)."""
    if level < 0:
        return None

    def show(done: int, total: int) -> None:
        width = 30
        fill = int(width * done / max(total, 1))
        sys.stderr.write(f"\r{label} [{'#' * fill}{'.' * (width - fill)}] {done}/{total}")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_output(out: "str | os.PathLike[str]", suffixes: Iterable[str] | None = None, what: str = "the output",
                 inputs: Iterable["str | os.PathLike[str]"] = ()) -> str:  # fmt: skip
    """Check an output file name before any work; returns its suffix (lower case). `-` (stdout) passes.

    An unknown suffix is a UsageError listing the supported ones; a missing folder, a folder in the file's
    place, or a name that is also one of ``inputs`` is an OutputError.
    """
    text = os.fspath(out)
    if text == STDIO:
        return ""
    p = Path(text)
    suffix = p.suffix.lower()
    allowed = tuple(s.lower() for s in suffixes) if suffixes else None
    if allowed and suffix not in allowed:
        given = suffix or "a name with no extension"
        raise UsageError(f"{text}: {what} is written as {', '.join(allowed)}, not {given}")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"{text}: folder {parent} does not exist")
    if p.is_dir():
        raise OutputError(f"{text}: is a folder; give a file name")
    for i in inputs:
        if os.fspath(i) != STDIO and _same_file(p, Path(i)):
            raise OutputError(f"{text}: is also the input; writing it would destroy the input (choose another name)")
    return suffix


def read_input(path: "str | os.PathLike[str]") -> bytes:
    """The bytes of an input file, or of stdin for `-`."""
    if os.fspath(path) == STDIO:
        return sys.stdin.buffer.read()
    return Path(path).read_bytes()


def load_sequence(path: "str | os.PathLike[str]"):
    """A FAP sequence from a .fap text or an .fba bitstream, by content; `-` reads stdin."""
    if os.fspath(path) != STDIO:
        from codec.files import load_sequence as from_file  # noqa: PLC0415

        return from_file(path)
    return sequence_from_bytes(sys.stdin.buffer.read(), "<stdin>")


def sequence_from_bytes(data: bytes, name: str):
    from codec.fapfile import fap_text, parse_fap  # noqa: PLC0415
    from codec.files import BITSTREAM_MAGIC  # noqa: PLC0415

    if data[:4] == BITSTREAM_MAGIC:
        from codec.bitstream import decode_full  # noqa: PLC0415

        return decode_full(data).sequence
    return parse_fap(fap_text(data, name), name)  # UTF-8, a byte-order mark dropped (codec.fapfile)


def write_output(path: "str | os.PathLike[str]", data: "bytes | str") -> None:
    """Write an output atomically (codec.atomic), or to stdout for `-`."""
    if os.fspath(path) == STDIO:
        sys.stdout.buffer.write(data.encode() if isinstance(data, str) else data)
        sys.stdout.buffer.flush()
        return
    from codec.atomic import atomic_write  # noqa: PLC0415

    atomic_write(path, data)
