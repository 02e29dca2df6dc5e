"""The fields of FBA predictive-mode planes (spec 5.3-5.6) and the state encoder and decoder share.

Public so that the DCT coder (codec.dct.stream*) can reuse the plane header, the mask/quant section and the
viseme/expression coding: ``write_plane_header``/``read_plane_header``, ``write_mask_section``/
``read_mask_section``, ``write_new_minmax``/``read_new_minmax``, ``viseme_expression_models`` and
``write_high_level``/``read_high_level``. Every project decision of the spec's "Bit accounting decisions"
lives in one named place here or in codec.arith / codec.bitio.

A little over 500 lines on purpose: this is the one place of the plane syntax and its decisions (and of what
every encoder refuses up front, ``check_codable``); split, the rules would be spread over several modules.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction

from codec.arith import decode_segment, encode_segment, uniform_model
from codec.bitio import BitReader, BitWriter
from codec.errors import BitstreamError, EncodeError
from codec.faps import GROUP_BOUNDS, GROUPS, I_RANGE, N_FAPS, P_RANGE, QP

FAP_PARAMSET_MASK = 1  # fba_paramset_mask bit for FAPs; 2 would be BAPs (not supported)
PREDICTIVE, DCT = 0, 1  # fba_object_coding_type
RANGE_DELTA = 60  # spec 5.4: ranges are sent in multiples of 60 quantised levels
MAX_RANGE_CODE = 31  # 5 bits
LOW_LEVEL = tuple(range(2, N_FAPS))  # 0-based indices of FAPs 3..68
GROUP_SIZES = tuple(g.size for g in GROUPS)
#: fap_mask_type. That 1 = unsent FAPs keep their value and 2 = the decoder interpolates them is
#: UNVERIFIED (spec 5.4, gap 2): recalled, not read in a source; visage treats 1 and 2 alike.
MASK_NONE, MASK_KEEP, MASK_INTERPOLATE, MASK_ALL = 0, 1, 2, 3

QP_LIST = [int(q) for q in QP]
#: Spec 5.4: default ranges (codes) when an I-plane sends none: table values rounded up to multiples of 60.
DEFAULT_I_CODE = [-(-int(v) // RANGE_DELTA) for v in I_RANGE]
DEFAULT_P_CODE = [-(-int(v) // RANGE_DELTA) for v in P_RANGE]

#: Frame numbers (planes + skipped frames) a stream may hold: 0 .. MAX_FRAMES - 1, 66 minutes at 25 fps. A decoded
#: frame costs about 770 bytes of arrays (68 values, masks, fields), so this keeps any decode near 100 MB whatever
#: the input claims: a skip count or a run of empty planes beyond it is refused at the field that crosses it, not
#: materialised (issue 17). The encoder refuses longer sequences, so that what it writes always decodes.
MAX_FRAMES = 100_000

MAX_SELECT_VISEME = 14
MAX_SELECT_EXPRESSION = 6
MAX_INTENSITY = 63  # the field's range: what a .fap file carries and the blend formula uses


# --- decisions ------------------------------------------------------------------------------------------------
def range_divisor(fap_quant: int) -> int:
    """Decision 4: fap_quant 0 means unquantised; ranges then divide by 1."""
    return fap_quant if fap_quant else 1


def qstep(fap_index: int, fap_quant: int) -> int:
    """Spec 5.5 + decision 4: qstep = QP[i] * fap_quant for FAPs 3..68; 1 when fap_quant is 0."""
    return QP_LIST[fap_index] * fap_quant if fap_quant else 1


def hl_step(fap_quant: int) -> int:
    """Decision 4: viseme_blend and expression_intensity are quantised with step fap_quant (1 when 0)."""
    return fap_quant if fap_quant else 1


def range_levels(code: int, fap_quant: int) -> int:
    """Spec 5.4: a range code v means v*60 / fap_quant levels (C integer division: truncation)."""
    return code * RANGE_DELTA // range_divisor(fap_quant)


def range_code_for(levels: int, fap_quant: int) -> int:
    """Smallest range code whose range holds ``levels`` (>= 0) quantised levels; may exceed 31 (caller checks)."""
    return -(-levels * range_divisor(fap_quant) // RANGE_DELTA)


def max_levels(fap_quant: int) -> int:
    """Decision 4: the largest |level| any range can hold (31*60 = 1860 at fap_quant 0 or 1)."""
    return range_levels(MAX_RANGE_CODE, fap_quant)


def hl_max_level(fap_quant: int) -> int:
    """Spec 5.6: blend/intensity alphabets are 0..floor((63 + floor(q/2)) / q) levels."""
    q = hl_step(fap_quant)
    return (MAX_INTENSITY + q // 2) // q


def hl_value(level: int, fap_quant: int) -> int:
    """Spec 5.6: a reconstructed blend/intensity is symbol * q, unclamped: the top level of fap_quant 2, 4, 8, 16
    gives 64 (issue 17). The renderer clamps to 0..63 where it applies the blend formula (muscles.resolve)."""
    return level * hl_step(fap_quant)


#: The largest blend/intensity any fap_quant reconstructs (75, at fap_quant 25): a decoded .fap may hold it, so
#: the encoder accepts up to this value (coded at the nearest level its alphabet has).
MAX_DECODED_INTENSITY = max(hl_max_level(q) * hl_step(q) for q in range(32))


def check_codable(seq) -> None:
    """What every mode refuses up front, so that it never writes what its decoder rejects (issue 17): no frames
    (``do { fba_object_plane() }`` needs one), frame numbers that are negative, do not increase or reach
    MAX_FRAMES, and FAP 3..68 values beyond 31 x 60 levels of QP (the largest any fap_quant >= 1 codes)."""
    import numpy as np  # noqa: PLC0415

    n = len(seq)
    if n == 0:
        raise EncodeError("the sequence has no frames: a stream needs at least one plane")
    fns = seq.frame_numbers
    if n > 1 and (np.diff(fns) <= 0).any():
        t = int(np.nonzero(np.diff(fns) <= 0)[0][0]) + 1
        raise EncodeError(f"frame numbers must increase: frame index {t} has number {fns[t]} after {fns[t - 1]}")
    if fns[0] < 0:
        raise EncodeError(f"frame numbers must not be negative (first is {fns[0]})")
    if fns[-1] >= MAX_FRAMES:
        raise EncodeError(f"frame number {fns[-1]} is beyond the {MAX_FRAMES} frames a stream may hold "
                          "(MAX_FRAMES, see docs/codec.md)")
    limit = np.array(QP_LIST, dtype=np.int64) * (MAX_RANGE_CODE * RANGE_DELTA)
    bad = seq.mask & (np.abs(seq.values) > limit)
    bad[:, :2] = False
    if bad.any():
        t, i = (int(x[0]) for x in np.nonzero(bad))
        from codec.faps import FAPS  # noqa: PLC0415

        raise EncodeError(f"frame {fns[t]}: {FAPS[i].name} = {seq.values[t, i]} is beyond what an FBA stream can "
                          f"code (|value| <= {limit[i]}, 31 x 60 levels of QP {QP_LIST[i]})")


# --- plane header (spec 5.3) -------------------------------------------------------------------------------------
@dataclass
class PlaneHeader:
    is_intra: bool
    paramset: int = FAP_PARAMSET_MASK
    frame_rate: tuple[int, int, int] | None = None  # (frame_rate, seconds, frequency_offset)
    time_code: tuple[int, int, int] | None = None  # (hours, minutes, seconds)
    skip: int = 0


def frame_rate_fields(fps: Fraction) -> tuple[int, int, int]:
    """(frame_rate 8 bits, seconds 4 bits = sixteenths, frequency_offset) for an exact rate, else EncodeError."""
    for offset, scale in ((0, Fraction(1)), (1, Fraction(1001, 1000))):
        base = Fraction(fps) * scale
        sixteenths = base * 16
        if sixteenths.denominator == 1:
            fr, sec = divmod(int(sixteenths), 16)
            if 0 <= fr <= 255:
                return fr, sec, offset
    raise EncodeError(f"frame rate {fps} cannot be coded (needs (n + k/16) or (n + k/16)*1000/1001, n <= 255; "
                      "NTSC 29.97 is 30000/1001)")


def fields_frame_rate(fields: tuple[int, int, int]) -> Fraction:
    fr, sec, offset = fields
    rate = Fraction(fr) + Fraction(sec, 16)
    return rate * Fraction(1000, 1001) if offset else rate


def write_skip(w: BitWriter, skip: int) -> None:
    """number_of_frames_to_skip as 4-bit groups, repeated while a group is 15 (spec 5.3)."""
    while True:
        g = min(skip, 15)
        w.write(g, 4)
        skip -= g
        if g < 15:
            return


def write_plane_header(w: BitWriter, h: PlaneHeader) -> None:
    w.write_bit(h.is_intra)
    w.write(h.paramset, 2)
    if h.paramset & FAP_PARAMSET_MASK:
        if h.is_intra:
            w.write_bit(h.frame_rate is not None)
            if h.frame_rate is not None:
                fr, sec, off = h.frame_rate
                w.write(fr, 8)
                w.write(sec, 4)
                w.write_bit(off)
            w.write_bit(h.time_code is not None)
            if h.time_code is not None:
                hh, mm, ss = h.time_code
                w.write(hh, 5)
                w.write(mm, 6)
                w.write_bit(1)  # marker_bit
                w.write(ss, 6)
        w.write_bit(h.skip > 0)
        if h.skip > 0:
            write_skip(w, h.skip)


def read_plane_header(r: BitReader, max_skip: int = 1 << 40) -> PlaneHeader:
    """Read a plane header; BAP planes are refused (FAPs only), hostile skip counts are bounded."""
    at = r.pos
    is_intra = bool(r.read_bit("is_intra"))
    paramset = r.read(2, "fba_paramset_mask")
    if paramset != FAP_PARAMSET_MASK:
        what = "no parameters" if paramset == 0 else "BAPs (body animation), which this decoder does not support"
        raise r.error(f"fba_paramset_mask {paramset}: {what}", "fba_paramset_mask", at + 1)
    h = PlaneHeader(is_intra, paramset)
    if is_intra:
        if r.read_bit("is_frame_rate"):
            h.frame_rate = (r.read(8, "frame_rate"), r.read(4, "seconds"), r.read_bit("frequency_offset"))
            if h.frame_rate[0] == 0 and h.frame_rate[1] == 0:
                raise r.error("frame rate 0", "frame_rate")
        if r.read_bit("is_time_code"):
            hh = r.read(5, "time_code_hours")
            mm = r.read(6, "time_code_minutes")
            if not r.read_bit("marker_bit"):
                raise r.error("marker bit in time_code is 0", "marker_bit")
            h.time_code = (hh, mm, r.read(6, "time_code_seconds"))
    if r.read_bit("skip_frames"):
        total = 0
        while True:
            g = r.read(4, "number_of_frames_to_skip")
            total += g
            if g < 15:
                break
            if total > max_skip:
                raise r.error(f"number_of_frames_to_skip above {max_skip}: the stream would hold more frames than "
                              f"the limit of {MAX_FRAMES} (MAX_FRAMES, see docs/codec.md)", "number_of_frames_to_skip")
        h.skip = total
    return h


# --- mask/quant section of I-planes (spec 5.4) ------------------------------------------------------------------
@dataclass
class IntraParams:
    fap_quant: int
    mask_types: list[int]  # per group 1..10
    mask: list[bool]  # 68 entries
    gender: int = 0
    coding_type: int = PREDICTIVE


def mask_types_for(mask: list[bool], interpolate: list[bool]) -> list[int]:
    """Per group: 0 none sent, 3 all sent, else 2 if an unsent FAP is to be interpolated, else 1."""
    types = []
    for g in range(10):
        a, b = GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]
        sent = mask[a:b]
        interp = any(interpolate[i] and not mask[i] for i in range(a, b))
        if interp:
            types.append(MASK_INTERPOLATE)
        elif all(sent):
            types.append(MASK_ALL)
        elif not any(sent):
            types.append(MASK_NONE)
        else:
            types.append(MASK_KEEP)
    return types


def write_mask_section(w: BitWriter, p: IntraParams) -> None:
    """fap_quant, per group marker + mask type (+ mask), gender, coding type."""
    w.write(p.fap_quant, 5)
    for g in range(10):
        w.write_bit(1)  # marker_bit
        t = p.mask_types[g]
        w.write(t, 2)
        if t in (MASK_KEEP, MASK_INTERPOLATE):
            for i in range(GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]):
                w.write_bit(p.mask[i])
    w.write_bit(p.gender)
    w.write_bit(p.coding_type)


def read_mask_section(r: BitReader) -> IntraParams:
    fap_quant = r.read(5, "fap_quant")
    types = []
    mask = [False] * N_FAPS
    for g in range(10):
        if not r.read_bit(f"marker_bit (group {g + 1})"):
            raise r.error("marker bit is 0", f"marker_bit (group {g + 1})", r.pos - 1)
        t = r.read(2, f"fap_mask_type (group {g + 1})")
        types.append(t)
        a, b = GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1]
        if t in (MASK_KEEP, MASK_INTERPOLATE):
            bits = r.read(b - a, f"fap_group_mask (group {g + 1})")
            for j in range(b - a):
                mask[a + j] = bool((bits >> (b - a - 1 - j)) & 1)
        elif t == MASK_ALL:
            mask[a:b] = [True] * (b - a)
    gender = r.read_bit("fba_suggested_gender")
    coding = r.read_bit("fba_object_coding_type")
    return IntraParams(fap_quant, types, mask, gender, coding)


# --- new min/max (spec 5.4, decision 7) -------------------------------------------------------------------------
RANGE_FIELDS = ("i_new_max", "i_new_min", "p_new_max", "p_new_min")


def _range_slots():
    """(fap index, marker before it) for FAPs 3..68: a marker before the 1st, 5th, 9th... FAP of each group."""
    slots = []
    for g in range(1, 10):
        for j, i in enumerate(range(GROUP_BOUNDS[g], GROUP_BOUNDS[g + 1])):
            slots.append((i, (j & 3) == 0))
    return tuple(slots)


RANGE_SLOTS = _range_slots()


def write_new_minmax(w: BitWriter, codes: list[list[int] | None], mask: list[bool]) -> None:
    """The four is_*_new_* flags, then for each flag set the 5-bit codes of the masked FAPs 3..68."""
    for c in codes:
        w.write_bit(c is not None)
    for c in codes:
        if c is None:
            continue
        for i, marker in RANGE_SLOTS:
            if marker:
                w.write_bit(1)
            if mask[i]:
                w.write(c[i], 5)


def read_new_minmax(r: BitReader, mask: list[bool]) -> list[list[int | None] | None]:
    """Per flag None (not sent) or 68 entries: the 5-bit code of each masked FAP, None for the others (spec 5.4
    sends a value only ``if (fap_mask[i])``; the FAPs not sent keep their previous range, issue 17)."""
    flags = [r.read_bit(f"is_{name}") for name in RANGE_FIELDS]
    out: list[list[int | None] | None] = []
    for name, flag in zip(RANGE_FIELDS, flags):
        if not flag:
            out.append(None)
            continue
        c: list[int | None] = [None] * N_FAPS
        for i, marker in RANGE_SLOTS:
            if marker and not r.read_bit(f"marker_bit ({name})"):
                raise r.error("marker bit is 0", f"marker_bit ({name})", r.pos - 1)
            if mask[i]:
                c[i] = r.read(5, f"{name} (FAP {i + 1})")
        out.append(c)
    return out


# --- shared state ---------------------------------------------------------------------------------------------
@dataclass
class CoderState:
    """What an I-plane establishes and P-planes use: quantiser, mask, ranges, models and predictors."""

    fap_quant: int = 0
    mask: list[bool] = field(default_factory=lambda: [False] * N_FAPS)
    mask_types: list[int] = field(default_factory=lambda: [0] * 10)
    coding_type: int = PREDICTIVE
    codes: list[list[int]] = field(
        default_factory=lambda: [list(DEFAULT_I_CODE), list(DEFAULT_I_CODE), list(DEFAULT_P_CODE), list(DEFAULT_P_CODE)]
    )
    have_intra: bool = False
    # derived per I-plane
    faps: list[int] = field(default_factory=list)  # masked FAPs 3..68 (0-based), in coding order
    steps: list[int] = field(default_factory=list)
    i_min: list[int] = field(default_factory=list)  # levels, per entry of `faps`
    i_max: list[int] = field(default_factory=list)
    p_min: list[int] = field(default_factory=list)
    p_max: list[int] = field(default_factory=list)
    intra_models: list[list[int]] = field(default_factory=list)
    inter_models: list[list[int]] = field(default_factory=list)
    pred: list[int] = field(default_factory=lambda: [0] * N_FAPS)
    vis_pred: list[int] = field(default_factory=lambda: [0, 0, 0])  # select1, select2, blend level
    exp_pred: list[int] = field(default_factory=lambda: [0, 0, 0, 0])  # s1, intensity1 level, s2, intensity2 level
    vis_inter: list[list[int]] = field(default_factory=list)
    exp_inter: list[list[int]] = field(default_factory=list)

    def begin_intra(self, p: IntraParams, new_codes: list[list[int | None] | None]) -> None:
        """Install an I-plane's parameters; decision 5: re-initialise every model.

        A range field sent updates only the masked FAPs' codes (the only ones it carries); every other code keeps
        its previous value, the spec 5.4 default until some I-plane sends one (issue 17)."""
        self.fap_quant = p.fap_quant
        self.mask = list(p.mask)
        self.mask_types = list(p.mask_types)
        self.coding_type = p.coding_type
        self.faps = [i for i in LOW_LEVEL if p.mask[i]]
        for k, c in enumerate(new_codes):
            if c is not None:
                row = self.codes[k]
                for i in self.faps:
                    row[i] = c[i]
        self.have_intra = True
        q = p.fap_quant
        self.steps = [qstep(i, q) for i in self.faps]
        imax, imin, pmax, pmin = self.codes
        self.i_max = [range_levels(imax[i], q) for i in self.faps]
        self.i_min = [-range_levels(imin[i], q) for i in self.faps]
        self.p_max = [range_levels(pmax[i], q) for i in self.faps]
        self.p_min = [-range_levels(pmin[i], q) for i in self.faps]
        cache: dict[int, list[int]] = {}
        self.intra_models = [cache.setdefault(a - b + 1, uniform_model(a - b + 1))
                             for a, b in zip(self.i_max, self.i_min)]
        self.inter_models = [uniform_model(a - b + 1) for a, b in zip(self.p_max, self.p_min)]
        vi, ei = viseme_expression_models(q, intra=False)
        self.vis_inter, self.exp_inter = vi, ei


def viseme_expression_models(fap_quant: int, intra: bool) -> tuple[list[list[int]], list[list[int]]]:
    """Fresh models of the viseme (select1, select2, blend) and expression (s1, i1, s2, i2) elements (spec 5.6)."""
    b = hl_max_level(fap_quant)
    if intra:
        vs, vb, es, eb = MAX_SELECT_VISEME + 1, b + 1, MAX_SELECT_EXPRESSION + 1, b + 1
    else:
        vs, vb, es, eb = 2 * MAX_SELECT_VISEME + 1, 2 * b + 1, 2 * MAX_SELECT_EXPRESSION + 1, 2 * b + 1
    return ([uniform_model(vs), uniform_model(vs), uniform_model(vb)],
            [uniform_model(es), uniform_model(eb), uniform_model(es), uniform_model(eb)])


# --- viseme and expression segments (spec 5.6) --------------------------------------------------------------------
def viseme_levels(vis: tuple[int, ...] | list[int], fap_quant: int, frame: int) -> list[int]:
    """(select1, select2, blend level) of a viseme field tuple; EncodeError for values outside the syntax."""
    s1, s2, blend = int(vis[0]), int(vis[1]), int(vis[2])
    for name, v, hi in (("viseme_select1", s1, MAX_SELECT_VISEME), ("viseme_select2", s2, MAX_SELECT_VISEME),
                        ("viseme_blend", blend, MAX_DECODED_INTENSITY)):
        if not 0 <= v <= hi:
            raise EncodeError(f"frame {frame}: {name} = {v} is outside 0..{_range_text(hi)}")
    return [s1, s2, _hl_level(blend, fap_quant)]


def _range_text(hi: int) -> str:
    return f"{MAX_INTENSITY} (up to {hi} from a decoded stream)" if hi == MAX_DECODED_INTENSITY else str(hi)


def expression_levels(exp: tuple[int, ...] | list[int], fap_quant: int, frame: int) -> list[int]:
    s1, i1, s2, i2 = (int(v) for v in exp[:4])
    for name, v, hi in (("expression_select1", s1, MAX_SELECT_EXPRESSION),
                        ("expression_intensity1", i1, MAX_DECODED_INTENSITY),
                        ("expression_select2", s2, MAX_SELECT_EXPRESSION),
                        ("expression_intensity2", i2, MAX_DECODED_INTENSITY)):
        if not 0 <= v <= hi:
            raise EncodeError(f"frame {frame}: {name} = {v} is outside 0..{_range_text(hi)}")
    return [s1, _hl_level(i1, fap_quant), s2, _hl_level(i2, fap_quant)]


def _hl_level(value: int, fap_quant: int) -> int:
    """The spec 5.5 reference quantiser (round half up: 63 at q 2 -> level 32 = 64), capped at the alphabet's top
    (only values above 63, which come from decoding at another quantiser, reach the cap)."""
    q = hl_step(fap_quant)
    return min((value + q // 2) // q, hl_max_level(fap_quant))


def _check_flag(v: int, name: str, frame: int) -> int:
    if v not in (0, 1):
        raise EncodeError(f"frame {frame}: {name} = {v} must be 0 or 1")
    return int(v)


def write_high_level(w: BitWriter, st: CoderState, which: str, levels: list[int], flags: list[int],
                     intra: bool, frame: int = 0) -> None:
    """One viseme or expression: its arithmetic segment then its raw bits (viseme_def / init_face, expression_def)."""
    q = st.fap_quant
    b = hl_max_level(q)
    if which == "viseme":
        pred, maxes = st.vis_pred, (MAX_SELECT_VISEME, MAX_SELECT_VISEME, b)
        names = ("viseme_def",)
    else:
        pred, maxes = st.exp_pred, (MAX_SELECT_EXPRESSION, b, MAX_SELECT_EXPRESSION, b)
        names = ("init_face", "expression_def")
    if intra:
        models = viseme_expression_models(q, True)[0 if which == "viseme" else 1]
        symbols = list(levels)
    else:
        models = st.vis_inter if which == "viseme" else st.exp_inter
        symbols = [lv - p + m for lv, p, m in zip(levels, pred, maxes)]
    encode_segment(w, models, symbols, adapt=not intra)
    pred[:] = levels
    for name, v in zip(names, flags):
        w.write_bit(_check_flag(v, name, frame))


def read_high_level(r: BitReader, st: CoderState, which: str, intra: bool) -> tuple[list[int], list[int]]:
    """Inverse of write_high_level: (field values with blend/intensity reconstructed, raw flag bits)."""
    q = st.fap_quant
    b = hl_max_level(q)
    if which == "viseme":
        pred, maxes, kinds = st.vis_pred, (MAX_SELECT_VISEME, MAX_SELECT_VISEME, b), "ssb"
        names = ("viseme_select1", "viseme_select2", "viseme_blend")
        nflags = 1
    else:
        pred, maxes, kinds = st.exp_pred, (MAX_SELECT_EXPRESSION, b, MAX_SELECT_EXPRESSION, b), "sbsb"
        names = ("expression_select1", "expression_intensity1", "expression_select2", "expression_intensity2")
        nflags = 2
    at = r.pos
    if intra:
        models = viseme_expression_models(q, True)[0 if which == "viseme" else 1]
        levels = decode_segment(r, models, False, which)
    else:
        models = st.vis_inter if which == "viseme" else st.exp_inter
        symbols = decode_segment(r, models, True, which)
        levels = [s - m + p for s, p, m in zip(symbols, pred, maxes)]
    for lv, m, name in zip(levels, maxes, names):
        if not 0 <= lv <= m:
            raise BitstreamError(f"{name} level {lv} outside 0..{m}", bit=at, frame=r.frame, field=name)
    pred[:] = levels
    values = [hl_value(lv, q) if k == "b" else lv for lv, k in zip(levels, kinds)]
    flag_names = ("viseme_def",) if which == "viseme" else ("init_face", "expression_def")
    flags = [r.read_bit(flag_names[j]) for j in range(nflags)]
    return values, flags


@dataclass
class DecodedFrame:
    """One decoded frame, as both modes' decoders give it (codec.decoder, codec.dct.stream)."""

    values: list[int]  # 68 entries (unsent FAPs hold the decoder's previous value)
    mask: list[bool]
    interpolate: list[bool]
    viseme: list[int]  # select1, select2, blend, def
    expression: list[int]  # select1, intensity1, select2, intensity2, init_face, def
    frame_number: int

