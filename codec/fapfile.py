"""The `.fap` text format (spec section 5.11): the interchange format of MPEG-4 face tools.

    # comments
    <version> <name> <frame_rate> <number_of_frames>
    <68 mask bits>                       per frame: a mask line ...
    <frame_number> <values of masked FAPs>   ... and a data line

FAP 1 takes 4 numbers (select1 select2 blend def), FAP 2 takes 6 (select1 intensity1
select2 intensity2 init_face def), every other FAP one integer in FAPU. Version 2.1 is
written; 2.0 and 2.2 headers are read (2.0's values are read as they stand: the /20 scaling
one reader applies is unexplained, spec gap 10, UNVERIFIED).

Reading is strict where a value could not be stored or would make the file unusable (issue 17): integers
beyond 64 bits, frame rates outside 0.001..1000 fps, negative frame numbers, and a declared frame count the
body cannot hold (checked before anything is allocated). It is lenient where the file is arguably valid: a
UTF-8 byte-order mark, UTF-8 in the name and comments, and a rate written to 6 decimals that is one of the
1000/1001 rates the bitstream codes (29.970030 reads back as 30000/1001).
"""

from __future__ import annotations

import os
import re
from fractions import Fraction
from pathlib import Path

import numpy as np

from codec.atomic import atomic_write
from codec.errors import FapFileError
from codec.faps import N_FAPS
from codec.sequence import FapSequence

VERSIONS = ("2.0", "2.1", "2.2")
WRITE_VERSION = "2.1"
MIN_FPS, MAX_FPS = Fraction(1, 1000), Fraction(1000)
_INT = re.compile(r"[+-]?[0-9]+")
_INT64 = 2**63 - 1


def _int(tok: str, path: str, line: int, what: str) -> int:
    if not _INT.fullmatch(tok):
        shown = tok if len(tok) <= 40 else tok[:40] + "..."
        raise FapFileError(path, line, f"{what}: expected an integer, found {shown!r}")
    if len(tok) > 20 or abs(int(tok)) > _INT64:
        raise FapFileError(path, line, f"{what}: {tok[:24]}{'...' if len(tok) > 24 else ''} is beyond a 64-bit "
                                       "integer")
    return int(tok)


def _frame_rate(tok: str, path: str, line: int) -> Fraction:
    """The header's rate, exact; a 6-decimal rate next to a 1000/1001 rate is read as that rate."""
    try:
        fps = Fraction(tok) if len(tok) <= 40 else None
    except (ValueError, ZeroDivisionError):
        fps = None
    if fps is None or not MIN_FPS <= fps <= MAX_FPS:
        raise FapFileError(path, line, f"header: frame rate must be a number from {float(MIN_FPS):g} to "
                                       f"{float(MAX_FPS):g} fps, found {tok[:40]!r}")
    ntsc = Fraction(round(fps * Fraction(1001, 1000) * 16), 16) * Fraction(1000, 1001)
    if fps.denominator != 1 and ntsc != fps and abs(ntsc - fps) <= Fraction(1, 10**6):
        return ntsc  # what format_fap writes for a 1000/1001 rate (e.g. 29.970030), read back exactly
    return fps


def parse_fap(text: str, path: str = "<string>") -> FapSequence:
    """Parse .fap text. Raises FapFileError naming the file, the line and what was expected."""
    text = text.removeprefix("\ufeff")  # a UTF-8 byte-order mark
    lines = [(n, ln.strip()) for n, ln in enumerate(text.replace("\r\n", "\n").replace("\r", "\n").split("\n"), 1)]
    comments = [ln[1:].strip() for _, ln in lines if ln.startswith("#")]
    body = [(n, ln) for n, ln in lines if ln and not ln.startswith("#")]
    if not body:
        raise FapFileError(path, None, "empty file: expected a header line '<version> <name> <fps> <frames>'")
    hline, header = body[0]
    toks = header.split()
    if len(toks) < 4:
        raise FapFileError(path, hline, f"header: expected '<version> <name> <fps> <frames>', found {len(toks)} tokens")
    version, fps_tok, n_tok = toks[0], toks[-2], toks[-1]
    name = " ".join(toks[1:-2])
    if version not in VERSIONS:
        raise FapFileError(path, hline, f"header: unknown version {version!r} (expected one of {', '.join(VERSIONS)})")
    fps = _frame_rate(fps_tok, path, hline)
    n_frames = _int(n_tok, path, hline, "header: number of frames")
    if n_frames < 0:
        raise FapFileError(path, hline, f"header: number of frames must be >= 0, found {n_frames}")

    rest = body[1:]
    if len(rest) > 2 * n_frames:
        extra = rest[2 * n_frames][0]
        raise FapFileError(path, extra, f"the header says {n_frames} frames, but more lines follow")
    rows = min(n_frames, (len(rest) + 1) // 2)  # what the body can hold: a huge count allocates nothing
    values = np.zeros((rows, N_FAPS), np.int64)
    mask = np.zeros((rows, N_FAPS), bool)
    vis = np.zeros((rows, 4), np.int64)
    expr = np.zeros((rows, 6), np.int64)
    numbers = np.zeros(rows, np.int64)
    last_line = body[-1][0]
    for f in range(n_frames):
        if 2 * f >= len(rest):
            raise FapFileError(
                path, last_line, f"truncated: the header says {n_frames} frames, the file ends after {f}"
            )
        mline, mtext = rest[2 * f]
        bits = mtext.split()
        if len(bits) != N_FAPS:
            raise FapFileError(path, mline, f"mask line of frame {f}: expected {N_FAPS} mask bits, found {len(bits)}")
        for j, b in enumerate(bits):
            if b not in ("0", "1"):
                raise FapFileError(path, mline, f"mask line of frame {f}: bit {j + 1} must be 0 or 1, found {b!r}")
        m = np.array([b == "1" for b in bits])
        expected = 1 + int(m[2:].sum()) + 4 * int(m[0]) + 6 * int(m[1])
        if 2 * f + 1 >= len(rest):
            raise FapFileError(path, mline, f"truncated: frame {f} has a mask line but no data line")
        dline, dtext = rest[2 * f + 1]
        toks = dtext.split()
        if len(toks) != expected:
            raise FapFileError(
                path,
                dline,
                f"data line of frame {f}: expected {expected} numbers (frame number + masked values), "
                f"found {len(toks)}",
            )
        nums = [_int(t, path, dline, f"data line of frame {f}, token {k + 1}") for k, t in enumerate(toks)]
        if nums[0] < 0:
            raise FapFileError(path, dline, f"frame number {nums[0]} is negative (frame numbers start at 0)")
        numbers[f] = nums[0]
        if f and numbers[f] <= numbers[f - 1]:
            raise FapFileError(
                path, dline, f"frame number {numbers[f]} does not follow {numbers[f - 1]} (frame numbers must increase)"
            )
        k = 1
        if m[0]:
            vis[f] = nums[k : k + 4]
            k += 4
        if m[1]:
            expr[f] = nums[k : k + 6]
            k += 6
        idx = np.nonzero(m[2:])[0] + 2
        values[f, idx] = nums[k:]
        mask[f] = m
    return FapSequence(values, mask, vis, expr, fps, numbers, name=name, comments=comments)


def read_fap(path: "str | os.PathLike[str]") -> FapSequence:
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise FapFileError(str(p), None, f"cannot read: {e.strerror}") from None
    return parse_fap(fap_text(data, str(p)), str(p))


def fap_text(data: bytes, path: str) -> str:
    """The text of .fap bytes: UTF-8 (ASCII is a part of it), a byte-order mark dropped; else FapFileError."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise FapFileError(path, line, f"not a text .fap file (byte {e.start} is not UTF-8 text)") from None


def _fmt_fps(fps: Fraction) -> str:
    if fps.denominator == 1:
        return str(fps.numerator)
    return repr(float(fps)) if Fraction(float(fps)) == fps else f"{float(fps):.6f}"


def format_fap(seq: FapSequence) -> str:
    """The sequence as .fap 2.1 text (LF line endings). Only masked values are written."""
    out = [f"# {c}" for c in seq.comments]
    name = seq.name.replace("\n", " ").strip() or "untitled"
    out.append(f"{WRITE_VERSION} {name} {_fmt_fps(seq.fps)} {len(seq)}")
    for f in range(len(seq)):
        m = seq.mask[f]
        out.append(" ".join("1" if b else "0" for b in m))
        nums = [int(seq.frame_numbers[f])]
        if m[0]:
            nums += seq.viseme[f].tolist()
        if m[1]:
            nums += seq.expression[f].tolist()
        nums += seq.values[f, 2:][m[2:]].tolist()
        out.append(" ".join(map(str, nums)))
    return "\n".join(out) + "\n"


def write_fap(seq: FapSequence, path: "str | os.PathLike[str]") -> None:
    atomic_write(path, format_fap(seq))
