"""The predictive-mode FBA encoder and its two policies (issue 3).

``plain``: straight rounding (the reference quantiser of spec 5.5), an I-plane every ``intra_period`` frames
(25 unless given) and at every mask change, all four new-range flags and the frame rate in every I-plane, ranges
fitted to each group of pictures; frame-number gaps become skipped frames.

``default``: the same syntax and the same per-value bound |error| <= qstep/2, fewer bits:
* where two levels are within the bound (a tie), the one the adaptive model has seen more often is coded
  (closed loop: the choice is made on the encoder's own reconstruction, so errors never accumulate);
* without start codes an I-plane is not a random-access point a decoder could reach (nothing marks where it
  starts), so unless ``intra_period`` is given there are I-planes only at mask changes and where a difference
  does not fit its range (decision 7), and later I-planes only send
  the new min/max fields whose tighter alphabets save more bits than the fields cost (estimated exactly for the
  fresh adaptive models: coding K symbols over n costs log2((n+K-1)!/(n-1)!) bits plus a part that does not
  depend on n), and the frame rate only in the first I-plane; with start codes every I-plane is self-contained;
* frames identical to the previous one become skipped frames (except the last frame).
The first I-plane always sends every range so that the decoder's default ranges never matter (spec 5.4 warning).
"""

from __future__ import annotations

from math import lgamma, log

from codec.arith import encode_segment
from codec.bitio import FBA_OBJECT_PLANE_START_CODE, FBA_OBJECT_START_CODE, VISUAL_OBJECT_SEQUENCE_END_CODE, BitWriter
from codec.bitstream_syntax import (
    LOW_LEVEL,
    RANGE_SLOTS,
    CoderState,
    IntraParams,
    PlaneHeader,
    check_codable,
    expression_levels,
    frame_rate_fields,
    mask_types_for,
    max_levels,
    qstep,
    range_code_for,
    range_levels,
    viseme_levels,
    write_high_level,
    write_mask_section,
    write_new_minmax,
    write_plane_header,
)
from codec.errors import EncodeError
from codec.faps import FAPS
from codec.sequence import FapSequence

POLICIES = ("default", "plain")
DEFAULT_INTRA_PERIOD = 25
_LN2 = log(2.0)


def quantise_plain(x: int, step: int) -> int:
    """Spec 5.5 reference quantiser: 0 within half a step, else round half away from zero (integer halves)."""
    half = step >> 1
    a = -x if x < 0 else x
    if a <= half:
        return 0
    lv = (a + half) // step
    return -lv if x < 0 else lv


def _tie_alternative(x: int, step: int, lv: int) -> int | None:
    """The other level within |x - L*step| <= step/2 of ``lv``, if there is one (only at exact half-step ties)."""
    if step & 1 or x % step != step >> 1:
        return None
    return lv - 1 if lv * step > x else lv + 1


def _cheaper_tie(lv: int, alt: int, d: int, step: int, nxt: int | None, recon: int, counts: dict[int, int]) -> int:
    """Of two levels within the bound, the one whose symbol and the next frame's (straight-rounded) symbol have
    been seen more often (a product of counts ~ the adaptive model's probabilities); ties to the smaller level."""

    def score(level: int) -> int:
        sc = counts.get(level, 0) + 1
        if nxt is not None:
            sc *= counts.get(quantise_plain(nxt - recon - level * step, step), 0) + 1
        return sc

    a, b = score(alt), score(lv)
    return alt if a > b or (a == b and abs(alt) < abs(lv)) else lv


def _hl_key(t: int, mask: list[bool], vis, exp, quant: int, fns) -> tuple:
    """What the viseme/expression part of frame ``t`` codes (levels and flags), for the skip test."""
    v = (tuple(viseme_levels(vis[t], quant, fns[t])), vis[t][3]) if mask[0] else None
    e = (tuple(expression_levels(exp[t], quant, fns[t])), exp[t][4], exp[t][5]) if mask[1] else None
    return v, e


def _adaptive_cost(n: int, k: int) -> float:
    """Bits of the n-dependent part of coding k symbols with a fresh adaptive model over n symbols."""
    if k == 0:
        return 0.0
    return (lgamma(n + k) - lgamma(n)) / _LN2


def _range_field_bits(mask: list[bool]) -> int:
    return sum(1 for i, marker in RANGE_SLOTS if marker) + 5 * sum(1 for i in LOW_LEVEL if mask[i])


class _Gop:
    """One I-plane and its P-planes: coded frame indices, skips, and the chosen levels per masked FAP."""

    def __init__(self, frames: list[int], skips: list[int], faps: list[int], levels: list[list[int]]):
        self.frames, self.skips, self.faps, self.levels = frames, skips, faps, levels  # levels[plane][k]


def effective_intra_period(intra_period: int | None, policy: str, start_codes: bool) -> int | None:
    """The I-plane period used: an explicit value always; else 25 (one random-access point a second at 25 fps),
    except for the default policy without start codes, whose I-planes no decoder could enter at: then None
    (I-planes only where the mask changes or a difference does not fit)."""
    if intra_period is not None:
        if isinstance(intra_period, bool) or not isinstance(intra_period, int) or intra_period < 1:
            raise EncodeError(f"intra period must be a positive number of frames, got {intra_period!r}")
        return intra_period
    if policy == "default" and not start_codes:
        return None
    return DEFAULT_INTRA_PERIOD


def encode_predictive(seq: FapSequence, *, quant: int = 1, intra_period: int | None = None,
                      start_codes: bool = False, policy: str = "default") -> bytes:
    """Encode ``seq`` as a predictive-mode FBA stream (see the module docstring for the policies)."""
    if policy not in POLICIES:
        raise EncodeError(f"unknown policy {policy!r} (choose from {', '.join(POLICIES)})")
    if isinstance(quant, bool) or not isinstance(quant, int) or not 0 <= quant <= 31:
        raise EncodeError(f"fap_quant must be an integer 0..31, got {quant!r}")
    period = effective_intra_period(intra_period, policy, start_codes)
    limit = period if period is not None else 1 << 62
    # the default policy with start codes keeps its random-access I-planes on a rhythm (every `limit` frames from
    # the first): they carry the start code and a time code, and a resyncing decoder places them exactly
    rhythm = policy == "default" and start_codes and period is not None
    smart = policy == "default"
    check_codable(seq)
    fr_fields = frame_rate_fields(seq.fps)
    n = len(seq)
    vals = seq.values.tolist()
    masks = seq.mask.tolist()
    interp = seq.interpolate.tolist()
    vis = seq.viseme.tolist()
    exp = seq.expression.tolist()
    fns = [int(f) for f in seq.frame_numbers]

    # which frames become planes, and the skip count of each
    coded: list[int] = []
    skips: list[int] = []
    last_fn = -1
    for t in range(n):
        if (smart and 0 < t < n - 1 and fns[t] == fns[t - 1] + 1 and not (rhythm and (fns[t] - fns[0]) % limit == 0)
                and _same_frame(t, t - 1, vals, masks, interp, vis, exp)):
            continue
        coded.append(t)
        skips.append(fns[t] - last_fn - 1)
        last_fn = fns[t]

    sig_cache: dict[bytes, tuple[tuple[bool, ...], tuple[int, ...]]] = {}
    mask_rows = seq.mask
    interp_rows = seq.interpolate

    def signature(t: int) -> tuple[tuple[bool, ...], tuple[int, ...]]:
        key = mask_rows[t].tobytes() + interp_rows[t].tobytes()
        s = sig_cache.get(key)
        if s is None:
            m = masks[t]
            s = (tuple(m), tuple(mask_types_for(m, interp[t])))
            sig_cache[key] = s
        return s

    w = BitWriter()
    w.write(FBA_OBJECT_START_CODE, 32)  # at offset 0: nothing precedes it, so no stuffing (see docs/codec.md)
    st = CoderState()
    maxl = max_levels(quant)
    first = True
    i = 0
    while i < len(coded):
        t0 = coded[i]
        sig = signature(t0)
        mask = list(sig[0])
        faps = [k for k in LOW_LEVEL if mask[k]]
        steps = [qstep(k, quant) for k in faps]
        # I levels
        ilev = []
        for k, step in zip(faps, steps):
            x = vals[t0][k]
            lv = quantise_plain(x, step)
            if smart:
                alt = _tie_alternative(x, step, lv)
                if alt is not None and abs(alt) < abs(lv):
                    lv = alt
            if abs(lv) > maxl:
                raise EncodeError(
                    f"frame {fns[t0]}: {FAPS[k].name} = {x} needs {abs(lv)} quantisation levels at fap_quant {quant}; "
                    f"at most {maxl} can be coded (31 x 60 / fap_quant, decision 4): the largest codable magnitude "
                    f"is {maxl * step}" + ("; use fap_quant >= 1" if quant == 0 else ""))
            ilev.append(lv)
        recon = [lv * s for lv, s in zip(ilev, steps)]
        gop_frames = [t0]
        gop_skips = [skips[i]]
        gop_levels = [ilev]
        counts: list[dict[int, int]] = [{} for _ in faps]
        hl_prev = _hl_key(t0, mask, vis, exp, quant, fns)
        j = i + 1
        while j < len(coded):
            t = coded[j]
            new_period = ((fns[t] - fns[0]) // limit != (fns[t0] - fns[0]) // limit if rhythm
                          else fns[t] - fns[t0] >= limit)
            if new_period or signature(t) != sig:
                break
            row = vals[t]
            plev = []
            ok = True
            for m, (k, step) in enumerate(zip(faps, steps)):
                d = row[k] - recon[m]
                lv = quantise_plain(d, step)
                if smart and not step & 1 and d % step == step >> 1:
                    # a tie: two levels are within the bound; code the one that, with the next frame's level it
                    # implies, the adaptive model has seen more often
                    alt = lv - 1 if lv * step > d else lv + 1
                    nxt = vals[coded[j + 1]][k] if j + 1 < len(coded) else None
                    lv = _cheaper_tie(lv, alt, d, step, nxt, recon[m], counts[m])
                if lv > maxl or -lv > maxl:
                    ok = False
                    break
                plev.append(lv)
            if not ok:
                break  # decision 7: a P difference that does not fit forces a new I-plane
            hl_now = _hl_key(t, mask, vis, exp, quant, fns)
            if smart and j + 1 < len(coded) and hl_now == hl_prev and not any(plev):
                # holding the previous frame keeps every value of this one within the bound: skip it
                skips[j + 1] += skips[j] + 1
                j += 1
                continue
            hl_prev = hl_now
            for m, lv in enumerate(plev):
                recon[m] += lv * steps[m]
                if smart:
                    c = counts[m]
                    c[lv] = c.get(lv, 0) + 1
            gop_frames.append(t)
            gop_skips.append(skips[j])
            gop_levels.append(plev)
            j += 1
        # with the rhythm, an I-plane forced between (mask change, decision 7) gets no start code: every resync
        # point is then on the rhythm
        marked = start_codes and (not rhythm or (fns[t0] - fns[0]) % limit == 0)
        _write_gop(w, st, _Gop(gop_frames, gop_skips, faps, gop_levels), sig, quant, fr_fields, first, smart,
                   marked, vis, exp, fns, seq.fps, start_codes)
        first = False
        i = j
    w.start_code(VISUAL_OBJECT_SEQUENCE_END_CODE)
    return w.getvalue()


def _same_frame(a: int, b: int, vals, masks, interp, vis, exp) -> bool:
    if masks[a] != masks[b] or interp[a] != interp[b]:
        return False
    m = masks[a]
    va, vb = vals[a], vals[b]
    if any(va[k] != vb[k] for k in LOW_LEVEL if m[k]):
        return False
    if m[0] and vis[a] != vis[b]:
        return False
    return not (m[1] and exp[a] != exp[b])


def _fitted_codes(g: _Gop, quant: int) -> list[list[int]]:
    """Smallest range codes (i max, i min, p max, p min) covering the GOP's I levels and P differences."""
    out = [[0] * 68 for _ in range(4)]
    for m, k in enumerate(g.faps):
        lv = g.levels[0][m]
        out[0][k] = range_code_for(max(lv, 0), quant)
        out[1][k] = range_code_for(max(-lv, 0), quant)
        hi = lo = 0
        for row in g.levels[1:]:
            v = row[m]
            if v > hi:
                hi = v
            elif -v > lo:
                lo = -v
        out[2][k] = range_code_for(hi, quant)
        out[3][k] = range_code_for(lo, quant)
    return out


def _choose_codes(st: CoderState, g: _Gop, fitted: list[list[int]], quant: int, mask: list[bool]) -> list:
    """Default policy: per pair (I max/min, P max/min) the cheapest of keep/send combinations that covers the data."""
    field_bits = _range_field_bits(mask)
    n_p = len(g.levels) - 1
    chosen: list[list[int] | None] = [None] * 4
    for a, b, intra in ((0, 1, True), (2, 3, False)):
        best = None
        for send_a in (False, True):
            for send_b in (False, True):
                ca = fitted[a] if send_a else st.codes[a]
                cb = fitted[b] if send_b else st.codes[b]
                if any(ca[k] < fitted[a][k] or cb[k] < fitted[b][k] for k in g.faps):
                    continue  # the kept range does not cover this GOP
                bits = field_bits * (send_a + send_b)
                for k in g.faps:
                    size = range_levels(ca[k], quant) + range_levels(cb[k], quant) + 1
                    bits += log(size) / _LN2 if intra else _adaptive_cost(size, n_p)
                if best is None or bits < best[0]:
                    best = (bits, send_a, send_b)
        assert best is not None  # sending both always covers
        chosen[a] = list(fitted[a]) if best[1] else None
        chosen[b] = list(fitted[b]) if best[2] else None
    return chosen


def time_code_of(frame_number: int, fps) -> tuple[int, int, int] | None:
    """(hours, minutes, seconds) of floor(frame_number / fps), None beyond the 5-bit hours. A decoder that
    resyncs at an I-plane places it by this (codec.decoder); the default policy writes it with start codes."""
    t = int(frame_number // fps)
    hh, rest = divmod(t, 3600)
    return (hh, rest // 60, rest % 60) if hh < 32 else None


def _write_gop(w: BitWriter, st: CoderState, g: _Gop, sig, quant: int, fr_fields, first: bool, smart: bool,
               marked: bool, vis, exp, fns, fps, self_contained: bool) -> None:
    """One I-plane and its P-planes; ``marked``: a plane start code (and, by the default policy, a time code)
    before the I-plane; ``self_contained``: every range and the frame rate in the I-plane (start codes)."""
    mask = list(sig[0])
    fitted = _fitted_codes(g, quant)
    if first or not smart or self_contained:
        codes: list = [list(c) for c in fitted]
    else:
        codes = _choose_codes(st, g, fitted, quant, mask)
    params = IntraParams(quant, list(sig[1]), mask)
    st.begin_intra(params, codes)
    for p, (t, skip, levels) in enumerate(zip(g.frames, g.skips, g.levels)):
        intra = p == 0
        if intra:
            if marked:
                w.start_code(FBA_OBJECT_PLANE_START_CODE)
            send_rate = first or not smart or self_contained
            tc = time_code_of(fns[t], fps) if smart and marked else None
            write_plane_header(w, PlaneHeader(True, frame_rate=fr_fields if send_rate else None, time_code=tc,
                                              skip=skip))
            write_mask_section(w, params)
            write_new_minmax(w, codes, mask)
        else:
            write_plane_header(w, PlaneHeader(False, skip=skip))
        if mask[0]:
            write_high_level(w, st, "viseme", viseme_levels(vis[t], quant, fns[t]), vis[t][3:4], intra, fns[t])
        if mask[1]:
            write_high_level(w, st, "expression", expression_levels(exp[t], quant, fns[t]), exp[t][4:6], intra, fns[t])
        if intra:
            symbols = [lv - mn for lv, mn in zip(levels, st.i_min)]
            encode_segment(w, st.intra_models, symbols, adapt=False)
        else:
            symbols = [lv - mn for lv, mn in zip(levels, st.p_min)]
            encode_segment(w, st.inter_models, symbols, adapt=True)
