"""The 16-bit adaptive arithmetic coder of FBA predictive mode (spec 5.7, decisions 1, 2 and 5).

The spec describes a model as a cumulative frequency table in *decreasing* order (``cumul[0]`` = total,
``cumul[n]`` = 0, symbol ``k`` owns ``[cumul[k+1], cumul[k])``) whose update adds 1 to ``cumul[0..s]``. Here a
model is ``[total, freq, tree, top]``: the frequencies, a Fenwick tree of them (``tree[i]`` sums ``freq`` over
``(i - lowbit(i), i]``) and the highest power of two <= n. Then ``cumul[s] = total - prefix(s)`` and an update is
O(log n) instead of O(n) -- the same numbers as the spec's table, found faster (the coded bits are identical).

A *segment* is what lies between a decoder reset and an encoder flush: :func:`encode_segment` codes a list of
symbols, each with its own model, and flushes; :func:`decode_segment` decodes one symbol per model and then
re-aligns the reader (decision 1). The 22-zeros stuffing rule (decision 2) is applied by both.
"""

from __future__ import annotations

from math import log2

from codec.bitio import BitReader, BitWriter
from codec.errors import BitstreamError

TOP = 65535
Q1 = 16384
Q2 = 32768
Q3 = 49152
MAX_FREQUENCY = 16383
#: Decision 2: after this many '0' bits from the coder a stuffing '1' is inserted (start-code emulation).
MAX_ZERO_RUN = 22
#: Decision 1: the decoder reads 16 bits at reset, the encoder's flush writes 2: the decoder is 14 ahead.
#: UNVERIFIED (spec 5.7, gap 5): derived by counting bits; the reference `adjust_bits()` was not visible.
LOOKAHEAD_EXCESS = 14

Model = list  # [total: int, freq: list[int], tree: list[int], top: int]

_TREES: dict[int, list[int]] = {}
_TREE_CACHE_SIZE = 256


def uniform_model(n: int) -> Model:
    """A fresh model over ``n`` symbols: every frequency 1 (spec 5.7 initialisation, decision 5)."""
    if n < 1:
        raise ValueError(f"alphabet of {n} symbols")
    tree = _TREES.get(n)
    if tree is None:
        if len(_TREES) >= _TREE_CACHE_SIZE:  # hostile streams may cycle through every size: stay bounded
            _TREES.clear()
        tree = _TREES[n] = [0] + [i & -i for i in range(1, n + 1)] + _padding(n)  # Fenwick tree of all-ones
    return [n, [1] * n, tree[:], 1 << (n.bit_length() - 1)]


_HUGE = 1 << 62


def _padding(n: int) -> list[int]:
    """Entries n+1 .. 2*top-1 of the tree: never below the search target, so the descent needs no bounds test."""
    top = 1 << (n.bit_length() - 1)
    return [_HUGE] * (2 * top - 1 - n)


def cumulative(model: Model) -> list[int]:
    """The spec's decreasing table ``cumul[0..n]`` of a model (for tests and inspection)."""
    out = [0]
    for f in reversed(model[1]):
        out.append(out[-1] + f)
    return out[::-1]


def halve(model: Model) -> None:
    """Halve all frequencies, rounding up (spec 5.7 at Max_frequency), and rebuild the tree."""
    freq = [(f + 1) >> 1 for f in model[1]]
    n = len(freq)
    tree = [0] + freq
    for i in range(1, n + 1):
        j = i + (i & -i)
        if j <= n:
            tree[j] += tree[i]
    tree += _padding(n)
    model[0] = sum(freq)
    model[1] = freq
    model[2] = tree


def update(model: Model, s: int) -> None:
    """Count symbol ``s`` (halving first when the total has reached Max_frequency)."""
    if model[0] == MAX_FREQUENCY:
        halve(model)
    model[0] += 1
    model[1][s] += 1
    tree = model[2]
    n = len(model[1])
    i = s + 1
    while i <= n:
        tree[i] += 1
        i += i & -i


def prefix(model: Model, s: int) -> int:
    """Sum of the frequencies of symbols 0..s-1 (so ``cumul[s] = total - prefix(s)``)."""
    tree = model[2]
    acc = 0
    while s:
        acc += tree[s]
        s &= s - 1
    return acc


def symbol_bits(model: Model, s: int) -> float:
    """Information content of ``s`` under ``model`` in bits (for statistics and encoder cost estimates)."""
    return log2(model[0] / model[1][s])


def encode_segment(w: BitWriter, models: list[Model], symbols: list[int], adapt: bool) -> int:
    """Code ``symbols[i]`` with ``models[i]`` (updated when ``adapt``), then flush. Returns the bits written.

    Bits are batched in an int accumulator and handed to the writer in chunks.
    """
    low = 0
    high = TOP
    pending = 0
    zr = 0  # run of '0' bits written by the coder (decision 2)
    zmax = MAX_ZERO_RUN
    acc = 0
    nacc = 0
    start = w.bit_length
    for model, s in zip(models, symbols):
        tot = model[0]
        tree = model[2]
        # cumul[s] = tot - prefix(s); cumul[s+1] = cumul[s] - freq[s]
        i = s
        pre = 0
        while i:
            pre += tree[i]
            i &= i - 1
        c_hi = tot - pre
        c_lo = c_hi - model[1][s]
        length = high - low + 1
        high = low - 1 + (length * c_hi) // tot
        low = low + (length * c_lo) // tot
        if adapt:
            if tot == MAX_FREQUENCY:
                halve(model)
                tree = model[2]
            model[0] += 1
            freq = model[1]
            freq[s] += 1
            n = len(freq)
            i = s + 1
            while i <= n:
                tree[i] += 1
                i += i & -i
        while True:
            if high < Q2:
                bit = 0
            elif low >= Q2:
                bit = 1
                low -= Q2
                high -= Q2
            elif low >= Q1 and high < Q3:
                pending += 1
                low = (low - Q1) << 1
                high = ((high - Q1) << 1) | 1
                continue
            else:
                break
            low <<= 1
            high = (high << 1) | 1
            # emit `bit` then `pending` opposite bits, through the stuffing layer
            if zr == zmax:
                acc = (acc << 1) | 1
                nacc += 1
                zr = 0
            acc = (acc << 1) | bit
            nacc += 1
            if bit:
                zr = 0
                while pending:
                    if zr == zmax:
                        acc = (acc << 1) | 1
                        nacc += 1
                        zr = 0
                    acc <<= 1
                    nacc += 1
                    zr += 1
                    pending -= 1
            else:
                zr += 1
                if pending:
                    if zr == zmax:
                        acc = (acc << 1) | 1
                        nacc += 1
                    acc = ((acc + 1) << pending) - 1  # append `pending` ones
                    nacc += pending
                    pending = 0
                    zr = 0
            if nacc > 48:
                w.write(acc, nacc)
                acc = 0
                nacc = 0
    # flush (spec encoder_flush): pending += 1; emit (low < Q1 ? 0 : 1) + pending opposite bits
    pending += 1
    bit = 0 if low < Q1 else 1
    if zr == zmax:
        acc = (acc << 1) | 1
        nacc += 1
        zr = 0
    acc = (acc << 1) | bit
    nacc += 1
    zr = 0 if bit else zr + 1
    for _ in range(pending):
        if zr == zmax:
            acc = (acc << 1) | 1
            nacc += 1
            zr = 0
        acc = (acc << 1) | (1 - bit)
        nacc += 1
        zr = 0 if bit == 0 else zr + 1
    w.write(acc, nacc)
    return w.bit_length - start


def decode_segment(r: BitReader, models: list[Model], adapt: bool, field: str = "arithmetic segment",
                   costs: list[float] | None = None) -> list[int]:
    """Decode one symbol per model (updating when ``adapt``) and re-align ``r`` after the flush (decision 1).

    Reads past the end of the data as '0' look-ahead, but raises BitstreamError when the segment itself (its
    S + 2 logical bits) does not fit, when the interval invariant breaks (corrupt data), or when a stuffing bit
    inside the segment is not '1' (decision 2). With ``costs``, appends each symbol's information in bits.
    """
    bits = r.bit_array  # one byte per bit, zero-padded: look-ahead past the end reads '0'
    packed = r.padded  # the same bits packed, for reading several at once
    nbits = r.nbits
    pos = r.pos
    start = pos
    limit = nbits + 64  # well inside the padding; a segment that needs more is truncated
    zr = 0
    zmax = MAX_ZERO_RUN
    discards: list[tuple[int, int, int]] = []  # (logical index of the bit that follows, value, physical pos)
    code = 0
    # reset: 16 bits through the stuffing layer
    for _ in range(16):
        if zr == zmax:
            discards.append((pos - start - len(discards) + 1, bits[pos], pos))
            pos += 1
            zr = 0
        b = bits[pos]
        pos += 1
        zr = 0 if b else zr + 1
        code = (code << 1) | b
    low = 0
    high = TOP
    out = []
    append = out.append
    for model in models:
        if not low <= code <= high:
            if pos > nbits:  # the look-ahead ran into the zero padding: the stream ends inside this segment
                raise BitstreamError("arithmetic segment runs past the end of the stream", bit=start,
                                     frame=r.frame, field=field)
            raise BitstreamError("arithmetic decoder left its interval (corrupt data)", bit=pos, frame=r.frame,
                                 field=field)
        tot = model[0]
        tree = model[2]
        length = high - low + 1
        cum = ((code - low + 1) * tot - 1) // length
        # find s with cumul[s+1] <= cum < cumul[s], i.e. prefix(s) < tot - cum <= prefix(s + 1)
        rem = tot - cum
        s = 0
        step = model[3]
        while step:
            t = tree[s + step]
            if t < rem:
                s += step
                rem -= t
            step >>= 1
        freqs = model[1]
        freq = freqs[s]
        c_hi = cum + rem  # tot - prefix(s)
        c_lo = c_hi - freq
        append(s)
        if costs is not None:
            costs.append(log2(tot / freq))
        high = low - 1 + (length * c_hi) // tot
        low = low + (length * c_lo) // tot
        if adapt:
            if tot == MAX_FREQUENCY:
                halve(model)
                tree = model[2]
                freqs = model[1]
            model[0] += 1
            freqs[s] += 1
            n = len(freqs)
            i = s + 1
            while i <= n:
                tree[i] += 1
                i += i & -i
        # renormalise (spec 5.7): first the k top bits on which low and high agree, shifted out at once (the
        # spec's "high < q2" / "low >= q2" steps; code shares those bits), then the underflow steps
        k = 16 - (low ^ high).bit_length()
        if k:
            low = (low << k) & 0xFFFF
            high = ((high << k) & 0xFFFF) | ((1 << k) - 1)
            if zr + k <= zmax:  # no stuffing bit can fall among these k bits: read them in one go
                end = pos + k
                e8 = (end + 7) >> 3
                v = (int.from_bytes(packed[pos >> 3:e8], "big") >> ((e8 << 3) - end)) & ((1 << k) - 1)
                pos = end
                zr = (v & -v).bit_length() - 1 if v else zr + k
                code = ((code << k) & 0xFFFF) | v
            else:
                for _ in range(k):
                    if zr == zmax:
                        discards.append((pos - start - len(discards) + 1, bits[pos], pos))
                        pos += 1
                        zr = 0
                    b = bits[pos]
                    pos += 1
                    zr = 0 if b else zr + 1
                    code = ((code << 1) & 0xFFFF) | b
        while low >= Q1 and high < Q3:
            low = (low - Q1) << 1
            high = ((high - Q1) << 1) | 1
            if zr == zmax:
                discards.append((pos - start - len(discards) + 1, bits[pos], pos))
                pos += 1
                zr = 0
            b = bits[pos]
            pos += 1
            zr = 0 if b else zr + 1
            code = ((code - Q1) << 1) | b
        if pos > limit:
            raise BitstreamError("arithmetic segment runs past the end of the stream", bit=start,
                                 frame=r.frame, field=field)
    # decision 1: keep S + 2 logical bits; undo the 14 look-ahead bits and any stuffing discarded among them
    logical = pos - start - len(discards)
    keep = logical - LOOKAHEAD_EXCESS
    back = LOOKAHEAD_EXCESS
    for idx, b, at in discards:
        if idx > keep:
            back += 1
        elif at >= nbits:  # a stuffing position in the zero padding: the segment itself is cut off (issue 15)
            raise BitstreamError("unexpected end of stream inside an arithmetic segment", bit=start, frame=r.frame,
                                 field=field)
        elif b != 1:
            raise BitstreamError("stuffing bit after 22 zeros is not '1'", bit=at, frame=r.frame, field=field)
    pos -= back
    if pos > nbits:
        raise BitstreamError("unexpected end of stream inside an arithmetic segment", bit=start, frame=r.frame,
                             field=field)
    r.pos = pos
    return out
