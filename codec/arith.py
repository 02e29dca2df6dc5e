"""The 16-bit adaptive arithmetic coder of FBA predictive mode (spec 5.7, decisions 1, 2 and 5).

A model is a cumulative frequency table in the spec's *decreasing* order, stored negated so that it is
ascending and ``bisect`` can search it: ``model[k] == -cumul[k]``, ``model[0] == -total``, ``model[n] == 0``;
symbol ``k`` owns ``[cumul[k+1], cumul[k])``. One list of ints per model keeps the inner loops in C where
possible (slice updates, bisect) and in plain int arithmetic elsewhere.

A *segment* is what lies between a decoder reset and an encoder flush: :func:`encode_segment` codes a list of
symbols, each with its own model, and flushes; :func:`decode_segment` decodes one symbol per model and then
re-aligns the reader (decision 1). The 22-zeros stuffing rule (decision 2) is applied by both.
"""

from __future__ import annotations

from bisect import bisect_left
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
LOOKAHEAD_EXCESS = 14


def uniform_model(n: int) -> list[int]:
    """A fresh model over ``n`` symbols: every frequency 1 (spec 5.7 initialisation, decision 5)."""
    if n < 1:
        raise ValueError(f"alphabet of {n} symbols")
    return list(range(-n, 1))


def halve(model: list[int]) -> None:
    """Halve all frequencies, rounding up (spec 5.7 at Max_frequency), rebuilding the table from the top."""
    n = len(model) - 1
    acc = 0
    for k in range(n - 1, -1, -1):
        freq = model[k + 1] - model[k]  # cumul[k] - cumul[k+1]
        acc -= (freq + 1) >> 1
        model[k] = acc
    # model[n] stays 0


def update(model: list[int], s: int) -> None:
    """Count symbol ``s`` (halving first when the total has reached Max_frequency)."""
    if model[0] == -MAX_FREQUENCY:
        halve(model)
    model[: s + 1] = map(_DEC, model[: s + 1])


_DEC = (-1).__add__


def symbol_bits(model: list[int], s: int) -> float:
    """Information content of ``s`` under ``model`` in bits (for statistics and encoder cost estimates)."""
    return log2(model[0] / (model[s] - model[s + 1]))


def encode_segment(w: BitWriter, models: list[list[int]], symbols: list[int], adapt: bool) -> int:
    """Code ``symbols[i]`` with ``models[i]`` (updated when ``adapt``), then flush. Returns the bits written.

    Bits are batched in an int accumulator and handed to the writer in chunks.
    """
    low = 0
    high = TOP
    pending = 0
    zr = 0  # run of '0' bits written by the coder (decision 2)
    acc = 0
    nacc = 0
    start = w.bit_length
    halve_at = -MAX_FREQUENCY
    dec = _DEC
    for model, s in zip(models, symbols):
        tot = -model[0]
        length = high - low + 1
        high = low - 1 + (length * -model[s]) // tot
        low = low + (length * -model[s + 1]) // tot
        if adapt:
            if model[0] == halve_at:
                halve(model)
            model[: s + 1] = map(dec, model[: s + 1])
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
            if zr == MAX_ZERO_RUN:
                acc = (acc << 1) | 1
                nacc += 1
                zr = 0
            acc = (acc << 1) | bit
            nacc += 1
            if bit:
                zr = 0
                while pending:
                    if zr == MAX_ZERO_RUN:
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
                    if zr == MAX_ZERO_RUN:
                        acc = (acc << 1) | 1
                        nacc += 1
                    acc = (((acc + 1) << pending) - 1)  # append `pending` ones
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
    if zr == MAX_ZERO_RUN:
        acc = (acc << 1) | 1
        nacc += 1
        zr = 0
    acc = (acc << 1) | bit
    nacc += 1
    zr = 0 if bit else zr + 1
    for _ in range(pending):
        if zr == MAX_ZERO_RUN:
            acc = (acc << 1) | 1
            nacc += 1
            zr = 0
        acc = (acc << 1) | (1 - bit)
        nacc += 1
        zr = 0 if bit == 0 else zr + 1
    w.write(acc, nacc)
    return w.bit_length - start


def decode_segment(r: BitReader, models: list[list[int]], adapt: bool, field: str = "arithmetic segment",
                   costs: list[float] | None = None) -> list[int]:
    """Decode one symbol per model (updating when ``adapt``) and re-align ``r`` after the flush (decision 1).

    Reads past the end of the data as '0' look-ahead, but raises BitstreamError when the segment itself (its
    S + 2 logical bits) does not fit, when the interval invariant breaks (corrupt data), or when a stuffing bit
    inside the segment is not '1' (decision 2). With ``costs``, appends each symbol's information in bits.
    """
    data = r.data
    nbits = r.nbits
    pos = r.pos
    start = pos
    limit = nbits + 64  # never wander further than this past the end
    zr = 0
    discards: list[tuple[int, int, int]] = []  # (logical index of the bit that follows, value, physical pos)
    logical = 0
    code = 0
    # reset: 16 bits through the stuffing layer
    for _ in range(16):
        if zr == MAX_ZERO_RUN:
            b = (data[pos >> 3] >> (7 - (pos & 7))) & 1 if pos < nbits else 0
            discards.append((logical + 1, b, pos))
            pos += 1
            zr = 0
        b = (data[pos >> 3] >> (7 - (pos & 7))) & 1 if pos < nbits else 0
        pos += 1
        logical += 1
        zr = 0 if b else zr + 1
        code = (code << 1) | b
    low = 0
    high = TOP
    out = []
    append = out.append
    halve_at = -MAX_FREQUENCY
    dec = _DEC
    for model in models:
        if not low <= code <= high:
            raise BitstreamError("arithmetic decoder left its interval (corrupt data)", bit=pos, frame=r.frame,
                                 field=field)
        tot = -model[0]
        length = high - low + 1
        cum = ((code - low + 1) * tot - 1) // length
        k = bisect_left(model, -cum, 1)  # first k >= 1 with cumul[k] <= cum
        s = k - 1
        append(s)
        if costs is not None:
            costs.append(log2(tot / (model[k] - model[s])))
        high = low - 1 + (length * -model[s]) // tot
        low = low + (length * -model[k]) // tot
        if adapt:
            if model[0] == halve_at:
                halve(model)
            model[:k] = map(dec, model[:k])
        while True:
            if high < Q2:
                pass
            elif low >= Q2:
                low -= Q2
                high -= Q2
                code -= Q2
            elif low >= Q1 and high < Q3:
                low -= Q1
                high -= Q1
                code -= Q1
            else:
                break
            low <<= 1
            high = (high << 1) | 1
            if zr == MAX_ZERO_RUN:
                b = (data[pos >> 3] >> (7 - (pos & 7))) & 1 if pos < nbits else 0
                discards.append((logical + 1, b, pos))
                pos += 1
                zr = 0
            b = (data[pos >> 3] >> (7 - (pos & 7))) & 1 if pos < nbits else 0
            pos += 1
            logical += 1
            zr = 0 if b else zr + 1
            code = (code << 1) | b
            if pos > limit:
                raise BitstreamError("arithmetic segment runs past the end of the stream", bit=start,
                                     frame=r.frame, field=field)
    # decision 1: keep S + 2 logical bits; undo the 14 look-ahead bits and any stuffing discarded among them
    keep = logical - LOOKAHEAD_EXCESS
    back = LOOKAHEAD_EXCESS
    for idx, b, at in discards:
        if idx > keep:
            back += 1
        elif b != 1:
            raise BitstreamError("stuffing bit after 22 zeros is not '1'", bit=at, frame=r.frame, field=field)
    pos -= back
    if pos > nbits:
        raise BitstreamError("unexpected end of stream inside an arithmetic segment", bit=start, frame=r.frame,
                             field=field)
    r.pos = pos
    return out
