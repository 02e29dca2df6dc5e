"""Reading a FAP sequence from a file of either kind: `.fap` text or an `.fba` bitstream, by content."""

from __future__ import annotations

import os

from codec.fapfile import read_fap
from codec.sequence import FapSequence

#: Every FBA bitstream starts with the visual object sequence start code.
BITSTREAM_MAGIC = b"\x00\x00\x01\xba"


def is_bitstream(path: "str | os.PathLike[str]") -> bool:
    """True when the file starts like an FBA bitstream (00 00 01 BA), whatever its name."""
    with open(path, "rb") as fh:
        return fh.read(4) == BITSTREAM_MAGIC


def load_sequence(path: "str | os.PathLike[str]") -> FapSequence:
    """Read a .fap text file or an .fba bitstream, chosen by content."""
    if is_bitstream(path):
        from codec.bitstream import decode_file  # noqa: PLC0415  (the bitstream codec loads on demand)

        return decode_file(path)
    return read_fap(path)
