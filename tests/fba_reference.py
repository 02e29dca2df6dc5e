"""A deliberately simple second decoder of FBA predictive-mode streams, written from the spec text
(../shared/spec/mpeg4-fba.md sections 5.1-5.8 and its "Bit accounting decisions") for the tests only.

It shares nothing with codec.bitstream_syntax, codec.arith, codec.bitio or codec.decoder: one bit per list
entry, the spec's decreasing cumulative table with its O(n) update, a linear symbol search. Only the per-FAP
tables of spec section 1 (QP, default I and P ranges, group sizes) come from codec.faps, which holds them as data.
Slow on purpose; used on short streams.
"""

from __future__ import annotations

from dataclasses import dataclass

from codec.faps import GROUPS, I_RANGE, P_RANGE, QP

TOP, HALF, QUARTER, THREE_QUARTERS, MAX_FREQUENCY = 65535, 32768, 16384, 49152, 16383


class RefError(Exception):
    """The reference decoder could not go on (a corrupt or unsupported stream)."""


@dataclass
class RefPlane:
    frame_number: int
    intra: bool
    mask: list[bool]  # 68
    values: dict[int, int]  # FAP number (3..68) -> value, masked FAPs only
    viseme: tuple | None  # select1, select2, blend, def
    expression: tuple | None  # select1, intensity1, select2, intensity2, init_face, def
    time_code: tuple | None
    fps: float | None


class _Model:
    """Spec 5.7: cumul[k] = n - k at first; symbol k owns [cumul[k+1], cumul[k])."""

    def __init__(self, n: int):
        self.freq = [1] * n
        self.cumul = [n - k for k in range(n + 1)]

    def update(self, s: int) -> None:
        if self.cumul[0] == MAX_FREQUENCY:
            n = len(self.freq)
            for k in range(n - 1, -1, -1):
                self.freq[k] = (self.freq[k] + 1) // 2
            self.cumul[n] = 0
            for k in range(n - 1, -1, -1):
                self.cumul[k] = self.cumul[k + 1] + self.freq[k]
        self.freq[s] += 1
        for k in range(s + 1):
            self.cumul[k] += 1


class _Reader:
    def __init__(self, data: bytes):
        self.bits = [(byte >> (7 - i)) & 1 for byte in data for i in range(8)]
        self.pos = 0

    def bit(self) -> int:
        if self.pos >= len(self.bits):
            raise RefError(f"read past the end at bit {self.pos}")
        self.pos += 1
        return self.bits[self.pos - 1]

    def read(self, n: int) -> int:
        v = 0
        for _ in range(n):
            v = 2 * v + self.bit()
        return v

    def start_code_at(self, pos: int) -> tuple[int, int] | None:
        """next_start_code() stuffing ('0' then '1's to the byte boundary, 0x7F when aligned) then 0x000001xx:
        (code, position after it); a bare aligned code is accepted too (decision 6, lenient)."""
        candidates = []
        stuff = 8 - pos % 8
        if pos + stuff <= len(self.bits) and self.bits[pos] == 0 and all(self.bits[pos + 1:pos + stuff]):
            candidates.append(pos + stuff)
        if pos % 8 == 0:
            candidates.append(pos)
        for at in candidates:
            if at + 32 <= len(self.bits):
                word = 0
                for b in self.bits[at:at + 32]:
                    word = 2 * word + b
                if word >> 8 == 1:
                    return word, at + 32
        return None


def _segment(r: _Reader, models: list[_Model], adapt: bool) -> list[int]:
    """One arithmetic segment (spec 5.7), then decision 1: back to just after the (S + 2)-th logical bit."""
    phys: list[int] = []  # physical position of each logical bit read
    discards: list[tuple[int, int]] = []  # (number of logical bits read before it, value)
    zeros = 0

    def next_bit() -> int:
        nonlocal zeros
        if zeros == 22:
            discards.append((len(phys), r.bits[r.pos] if r.pos < len(r.bits) else 0))
            r.pos += 1
            zeros = 0
        b = r.bits[r.pos] if r.pos < len(r.bits) else 0  # look-ahead past the end reads '0'
        phys.append(r.pos)
        r.pos += 1
        zeros = zeros + 1 if b == 0 else 0
        return b

    code = 0
    for _ in range(16):
        code = 2 * code + next_bit()
    low, high = 0, TOP
    out = []
    for m in models:
        length = high - low + 1
        cum = ((code - low + 1) * m.cumul[0] - 1) // length
        k = 1
        while k < len(m.cumul) and m.cumul[k] > cum:
            k += 1
        if k == len(m.cumul) or cum < 0:
            raise RefError("arithmetic code outside the model's interval")
        s = k - 1
        high = low - 1 + (length * m.cumul[k - 1]) // m.cumul[0]
        low = low + (length * m.cumul[k]) // m.cumul[0]
        while True:
            if high < HALF:
                pass
            elif low >= HALF:
                code, low, high = code - HALF, low - HALF, high - HALF
            elif low >= QUARTER and high < THREE_QUARTERS:
                code, low, high = code - QUARTER, low - QUARTER, high - QUARTER
            else:
                break
            low, high = 2 * low, 2 * high + 1
            code = 2 * code + next_bit()
        if adapt:
            m.update(s)
        out.append(s)
        if len(phys) > len(r.bits) + 64:
            raise RefError("segment runs past the end")
    keep = len(phys) - 14
    for before, value in discards:
        if before < keep and value != 1:
            raise RefError("stuffing bit is not '1'")
    r.pos = phys[keep - 1] + 1
    if r.pos > len(r.bits):
        raise RefError("segment ends past the end of the stream")
    return out


def decode_reference(data: bytes) -> list[RefPlane]:
    r = _Reader(data)
    if r.read(32) != 0x000001BA:
        raise RefError("no fba_object_start_code")
    sizes = [g.size for g in GROUPS]
    firsts = [sum(sizes[:g]) for g in range(10)]
    # spec 5.4: defaults when never sent: table values rounded up to multiples of 60, as codes v (range = v*60)
    ranges = [[-(-int(t) // 60) for t in table] for table in (I_RANGE, I_RANGE, P_RANGE, P_RANGE)]
    planes: list[RefPlane] = []
    frame_number = -1
    fps = None
    q = 0
    mask = [False] * 68
    have_intra = False
    prev = [0] * 68
    vis_prev = [0, 0, 0]
    exp_prev = [0, 0, 0, 0]
    inter: list[_Model] = []
    vis_inter: list[_Model] = []
    exp_inter: list[_Model] = []
    p_min: dict[int, int] = {}
    while True:
        sc = r.start_code_at(r.pos)
        if sc is not None:
            code, after = sc
            if code == 0x000001B1:
                return planes
            if code != 0x000001BB:
                raise RefError(f"start code {code:08X}")
            r.pos = after
        intra = r.bit() == 1
        if r.read(2) != 1:
            raise RefError("not a FAP plane")
        time_code = None
        if intra:
            if r.bit():
                fr, sec, off = r.read(8), r.read(4), r.bit()
                fps = (fr + sec / 16) * (1000 / 1001 if off else 1)
            if r.bit():
                hh, mm = r.read(5), r.read(6)
                if r.bit() != 1:
                    raise RefError("time code marker")
                time_code = (hh, mm, r.read(6))
        skip = 0
        if r.bit():
            while True:
                g = r.read(4)
                skip += g
                if g != 15:
                    break
        if intra:
            q = r.read(5)
            mask = [False] * 68
            for g in range(10):
                if r.bit() != 1:
                    raise RefError("mask marker")
                t = r.read(2)
                for j in range(sizes[g]):
                    if t in (1, 2):
                        mask[firsts[g] + j] = r.bit() == 1
                    elif t == 3:
                        mask[firsts[g] + j] = True
            r.bit()  # gender
            if r.bit() != 0:
                raise RefError("DCT mode: not covered by this reference")
            flags = [r.bit() for _ in range(4)]
            for f, flag in enumerate(flags):
                if not flag:
                    continue
                for g in range(1, 10):
                    for j in range(sizes[g]):
                        i = firsts[g] + j
                        if j % 4 == 0 and r.bit() != 1:
                            raise RefError("range marker")
                        if mask[i]:
                            ranges[f][i] = r.read(5)  # only masked FAPs: the others keep theirs
            have_intra = True
        elif not have_intra:
            raise RefError("P-plane first")
        div = q if q else 1
        step_hl = q if q else 1
        top = (63 + step_hl // 2) // step_hl
        faps = [i for i in range(2, 68) if mask[i]]
        imax = {i: ranges[0][i] * 60 // div for i in faps}
        imin = {i: -(ranges[1][i] * 60 // div) for i in faps}
        if intra:
            inter = [_Model(ranges[2][i] * 60 // div + ranges[3][i] * 60 // div + 1) for i in faps]
            p_min = {i: -(ranges[3][i] * 60 // div) for i in faps}
            vis_inter = [_Model(29), _Model(29), _Model(2 * top + 1)]
            exp_inter = [_Model(13), _Model(2 * top + 1), _Model(13), _Model(2 * top + 1)]
        viseme = expression = None
        if mask[0]:
            if intra:
                lv = _segment(r, [_Model(15), _Model(15), _Model(top + 1)], False)
            else:
                d = _segment(r, vis_inter, True)
                lv = [p + s - m for p, s, m in zip(vis_prev, d, (14, 14, top))]
            vis_prev = lv
            viseme = (lv[0], lv[1], lv[2] * step_hl, r.bit())
        if mask[1]:
            if intra:
                lv = _segment(r, [_Model(7), _Model(top + 1), _Model(7), _Model(top + 1)], False)
            else:
                d = _segment(r, exp_inter, True)
                lv = [p + s - m for p, s, m in zip(exp_prev, d, (6, top, 6, top))]
            exp_prev = lv
            init_face = r.bit()
            expression = (lv[0], lv[1] * step_hl, lv[2], lv[3] * step_hl, init_face, r.bit())
        qsteps = {i: int(QP[i]) * q if q else 1 for i in faps}
        if intra:
            syms = _segment(r, [_Model(imax[i] - imin[i] + 1) for i in faps], False)
            for i, s in zip(faps, syms):
                prev[i] = (s + imin[i]) * qsteps[i]
        else:
            syms = _segment(r, inter, True)
            for i, s in zip(faps, syms):
                prev[i] += (s + p_min[i]) * qsteps[i]
        frame_number += skip + 1
        planes.append(RefPlane(frame_number, intra, list(mask), {i + 1: prev[i] for i in faps}, viseme,
                               expression, time_code, fps))
