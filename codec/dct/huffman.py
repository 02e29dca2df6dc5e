"""Length-limited canonical Huffman codes: design from counts, encode to a BitWriter, decode from a BitReader.

Why canonical: a table is then fully described by its code lengths, so codec.dct.tables stores one short list
of lengths per table and anyone replacing them (with the normative tables, once public) edits numbers only.
Codes are assigned in order of (length, symbol index), shortest first, the usual canonical rule.

Decoding peeks ``max_len`` bits and looks the symbol up in a flat table of 2**max_len entries. Every table
built here is complete (the Kraft sum is exactly 1), so every bit pattern decodes to some symbol: corrupt input
shows up as a bad value or a read past the end, both reported by the caller with bit offset and field.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence

from codec.bitio import BitReader, BitWriter
from codec.errors import BitstreamError


def code_lengths(counts: Sequence[int], max_len: int) -> list[int]:
    """Huffman code lengths for ``counts`` (every symbol gets a code; zero counts are treated as 1).

    Lengths over ``max_len`` are folded back with the JPEG-style adjustment (ITU T.81 K.3 describes the
    idea): take two codes from the longest level, and split a shorter code to make room, until none is too
    long. The result is still a complete prefix code.
    """
    n = len(counts)
    if n < 2:
        raise ValueError("a Huffman table needs at least two symbols")
    if (1 << max_len) < n:
        raise ValueError(f"{n} symbols do not fit in codes of at most {max_len} bits")
    heap = [(max(int(c), 1), i, (i,)) for i, c in enumerate(counts)]
    heapq.heapify(heap)
    depth = [0] * n
    tie = n
    while len(heap) > 1:
        c1, _, s1 = heapq.heappop(heap)
        c2, _, s2 = heapq.heappop(heap)
        for s in s1 + s2:
            depth[s] += 1
        heapq.heappush(heap, (c1 + c2, tie, s1 + s2))
        tie += 1
    longest = max(depth)
    per_len = [0] * (max(longest, max_len) + 1)
    for d in depth:
        per_len[d] += 1
    for length in range(longest, max_len, -1):
        while per_len[length] > 0:
            j = length - 2
            while per_len[j] == 0:
                j -= 1
            per_len[length] -= 2
            per_len[length - 1] += 1
            per_len[j + 1] += 2
            per_len[j] -= 1
    # Hand the lengths back out: most frequent symbols get the shortest codes.
    order = sorted(range(n), key=lambda s: (depth[s], -max(int(counts[s]), 1), s))
    out = [0] * n
    pos = 0
    for length in range(1, max_len + 1):
        for _ in range(per_len[length]):
            out[order[pos]] = length
            pos += 1
    return out


def canonical_codes(lengths: Sequence[int]) -> list[int]:
    """The canonical code value of each symbol, given its length (shortest first, then by symbol index)."""
    kraft = sum(1 << (max(lengths) - length) for length in lengths)
    if any(length <= 0 for length in lengths) or kraft != 1 << max(lengths):
        raise ValueError("code lengths do not form a complete prefix code")
    codes = [0] * len(lengths)
    code = 0
    prev = 0
    for s in sorted(range(len(lengths)), key=lambda s: (lengths[s], s)):
        code <<= lengths[s] - prev
        prev = lengths[s]
        codes[s] = code
        code += 1
    return codes


class HuffmanTable:
    """One canonical code: ``write(bw, symbol)`` and ``read(br, field)``."""

    __slots__ = ("name", "lengths", "codes", "max_len", "_lookup")

    def __init__(self, name: str, lengths: Sequence[int]) -> None:
        self.name = name
        self.lengths = tuple(int(x) for x in lengths)
        self.codes = canonical_codes(self.lengths)
        self.max_len = max(self.lengths)
        lookup = [0] * (1 << self.max_len)
        for s, (code, length) in enumerate(zip(self.codes, self.lengths)):
            shift = self.max_len - length
            entry = (s << 5) | length
            start = code << shift
            lookup[start : start + (1 << shift)] = [entry] * (1 << shift)
        self._lookup = lookup

    def __len__(self) -> int:
        return len(self.lengths)

    def bits(self, symbol: int) -> int:
        return self.lengths[symbol]

    def write(self, bw: BitWriter, symbol: int) -> None:
        bw.write(self.codes[symbol], self.lengths[symbol])

    def read(self, br: BitReader, field: str | None = None) -> int:
        """Decode one symbol; near the end of the stream the missing look-ahead bits count as zeros.

        The look-ahead window is cut straight from ``br.data`` (the hot path of the DCT decoder); the reader's
        position moves by the code's length only.
        """
        pos = br.pos
        m = self.max_len
        end = pos + m
        nbits = br.nbits
        if end <= nbits:
            b1 = (end + 7) >> 3
            window = (int.from_bytes(br.data[pos >> 3 : b1], "big") >> ((b1 << 3) - end)) & ((1 << m) - 1)
        elif pos < nbits:
            left = nbits - pos
            window = br.read(left, field) << (m - left)
            br.pos = pos
        else:
            raise BitstreamError(f"unexpected end of stream reading a {self.name} code", bit=pos, frame=br.frame,
                                 field=field)
        entry = self._lookup[window]
        length = entry & 31
        if pos + length > nbits:
            raise BitstreamError(f"unexpected end of stream inside a {self.name} code", bit=pos, frame=br.frame,
                                 field=field)
        br.skip(length, field)
        return entry >> 5
