"""Keyframed FAP animation: keys at frames, interpolated per key (linear or smooth) into a FapSequence.

Why here: the editor's timeline and any script share one keyframe model, tested without Qt. A key
holds what a frame of a stream holds (68 values in FAPU, the transmitted mask, the viseme and
expression fields), so a decoded stream becomes a track with a key at every frame and a track becomes
a stream again with nothing lost at the keys.

Rules (one place for each):

* A key's ``interp`` chooses how the span *from* that key to the next one is filled: ``"linear"``,
  ``"smooth"`` (a monotone cubic Hermite: tangents by the Fritsch-Carlson rule, zero at the ends and
  at turning points, so a smooth span never overshoots its keys; between two keys it is the smoothstep)
  or ``"step"`` (the key's frame repeats until the next key, as a decoder repeats a frame before the
  frames a stream skips; a stream's key before a gap in its frame numbers gets this).
* A FAP a key does not transmit keeps the value of the last earlier key that does (0 before any),
  as a decoder keeps a value the stream does not resend (mask type 1). When an edit (recording a pose,
  setting a value) makes a FAP transmitted for the first time, every key starts transmitting it with
  the value the animation shows there, so one key's edit never changes what the other keys show.
* A frame between keys transmits what either neighbouring key transmits; values round to integers.
* Viseme and expression selects hold from the earlier key; blend and intensities interpolate when
  both keys select the same visemes / expressions; when they select others (none -> a viseme, joy ->
  sadness) the two keys' weights cross-fade (each viseme's weight blend/63 or 1 - blend/63, each
  expression's intensity/63), as long as two selects can express the mix; the ``def`` and
  ``init_face`` flags are set only on the key frame itself.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal

import numpy as np

from codec.faps import FAPS, N_FAPS
from codec.highlevel import MAX_BLEND
from codec.sequence import FapSequence, frame_rate
from muscles.versioned import declare

Interp = Literal["linear", "smooth", "step"]
INTERPOLATIONS: tuple[str, ...] = ("linear", "smooth", "step")
TRACK_FILE = declare("fba-studio.keytrack", 1)


class KeyframeError(ValueError):
    """An edit the track cannot make (a key onto another key, a frame before 0); names the frame."""


@dataclass
class Key:
    """One keyframe: what a stream's frame holds, plus how to interpolate towards the next key."""

    frame: int
    values: np.ndarray  # (68,) int64, FAPU
    mask: np.ndarray  # (68,) bool: what this key transmits
    viseme: np.ndarray = field(default_factory=lambda: np.zeros(4, np.int64))
    expression: np.ndarray = field(default_factory=lambda: np.zeros(6, np.int64))
    interp: str = "linear"

    def __post_init__(self) -> None:
        self.frame = int(self.frame)
        self.values = np.asarray(self.values, dtype=np.int64).reshape(N_FAPS).copy()
        self.mask = np.asarray(self.mask, dtype=bool).reshape(N_FAPS).copy()
        self.viseme = np.asarray(self.viseme, dtype=np.int64).reshape(4).copy()
        self.expression = np.asarray(self.expression, dtype=np.int64).reshape(6).copy()
        if self.frame < 0:
            raise KeyframeError(f"key at frame {self.frame}: frames start at 0")
        if self.interp not in INTERPOLATIONS:
            raise KeyframeError(
                f"key at frame {self.frame}: interpolation {self.interp!r} is not one of {INTERPOLATIONS}"
            )

    def copy(self, frame: int | None = None) -> "Key":
        at = self.frame if frame is None else frame
        return Key(at, self.values, self.mask, self.viseme, self.expression, self.interp)


def _tangents(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Fritsch-Carlson tangents (per frame) at each key, for every FAP column of y (n, k)."""
    n = len(x)
    m = np.zeros_like(y, dtype=np.float64)
    if n < 3:
        return m
    h = np.diff(x).astype(np.float64)[:, None]
    d = np.diff(y, axis=0) / h
    h0, h1 = h[:-1], h[1:]
    d0, d1 = d[:-1], d[1:]
    w1, w2 = 2 * h1 + h0, h1 + 2 * h0
    same = (d0 * d1) > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        harm = (w1 + w2) / (w1 / d0 + w2 / d1)
    m[1:-1] = np.where(same, harm, 0.0)
    return m


def _mix(a: dict[int, float], b: dict[int, float], w: float) -> dict[int, float]:
    ids = set(a) | set(b)
    out = {k: (1 - w) * a.get(k, 0.0) + w * b.get(k, 0.0) for k in ids if k}
    return {k: v for k, v in out.items() if v > 1e-9}


def _mix_viseme(a: np.ndarray, b: np.ndarray, w: float, hold: np.ndarray) -> np.ndarray:
    """select1, select2, blend between two viseme fields with different selects: viseme s1 weighs blend/63 and
    s2 the rest (0 = none), the weights cross-fade; what two selects cannot express holds ``hold``."""

    def weights(v):
        return {int(v[0]): v[2] / MAX_BLEND, int(v[1]): (1 - v[2] / MAX_BLEND)}

    m = sorted(_mix(weights(a), weights(b), w).items(), key=lambda kv: -kv[1])
    total = sum(p for _, p in m)
    if len(m) == 1:
        return np.array([m[0][0], 0, round(MAX_BLEND * m[0][1])], np.int64)
    if len(m) == 2 and abs(total - 1) < 1e-6:
        return np.array([m[0][0], m[1][0], round(MAX_BLEND * m[0][1])], np.int64)
    if not m:
        return np.zeros(3, np.int64)
    return np.asarray(hold[:3], np.int64)


def _mix_expression(a: np.ndarray, b: np.ndarray, w: float, hold: np.ndarray) -> np.ndarray:
    """select1, intensity1, select2, intensity2 cross-faded between keys with different selects."""

    def weights(e):
        out: dict[int, float] = {}
        for s, i in ((e[0], e[1]), (e[2], e[3])):
            out[int(s)] = out.get(int(s), 0.0) + i / MAX_BLEND
        return out

    m = sorted(_mix(weights(a), weights(b), w).items(), key=lambda kv: -kv[1])
    if len(m) > 2:
        return np.asarray(hold[:4], np.int64)
    m += [(0, 0.0)] * (2 - len(m))
    return np.array([m[0][0], round(MAX_BLEND * m[0][1]), m[1][0], round(MAX_BLEND * m[1][1])], np.int64)


class KeyTrack:
    """Keys by frame for one animation of ``length`` frames at ``fps``."""

    def __init__(self, length: int = 100, fps: "float | Fraction" = 25, name: str = "untitled") -> None:
        if length < 1:
            raise KeyframeError(f"a track has at least 1 frame, got {length}")
        self.length = int(length)
        self.fps = frame_rate(fps)
        self.name = name
        self._keys: dict[int, Key] = {}

    # ----------------------------------------------------------------- queries
    def __len__(self) -> int:
        return len(self._keys)

    def __contains__(self, frame: int) -> bool:
        return int(frame) in self._keys

    def __getitem__(self, frame: int) -> Key:
        try:
            return self._keys[int(frame)]
        except KeyError:
            raise KeyframeError(f"no key at frame {frame}") from None

    @property
    def frames(self) -> list[int]:
        return sorted(self._keys)

    def keys(self) -> list[Key]:
        return [self._keys[f] for f in self.frames]

    def active_mask(self) -> np.ndarray:
        """FAPs any key transmits."""
        out = np.zeros(N_FAPS, bool)
        for k in self._keys.values():
            out |= k.mask
        return out

    def copy(self) -> "KeyTrack":
        t = KeyTrack(self.length, self.fps, self.name)
        t._keys = {f: k.copy() for f, k in self._keys.items()}
        return t

    # ----------------------------------------------------------------- edits
    def put(self, key: Key) -> Key | None:
        """Insert or replace the key at ``key.frame``; returns the key it replaced, if any."""
        old = self._keys.get(key.frame)
        self._keys[key.frame] = key.copy()
        self.length = max(self.length, key.frame + 1)
        return old

    def record(
        self,
        frame: int,
        values: np.ndarray,
        viseme: "np.ndarray | None" = None,
        expression: "np.ndarray | None" = None,
        mask: "np.ndarray | None" = None,
        interp: str | None = None,
    ) -> Key:
        """A key from a pose. Default mask: FAPs the pose moves plus FAPs other keys transmit (so a FAP
        going back to 0 is sent), and the high-level FAPs when they select something."""
        values = np.asarray(values, dtype=np.int64).reshape(N_FAPS)
        vis = np.zeros(4, np.int64) if viseme is None else np.asarray(viseme, np.int64)
        expr = np.zeros(6, np.int64) if expression is None else np.asarray(expression, np.int64)
        if mask is None:
            mask = (values != 0) | self.active_mask()
            mask[0] = mask[0] or bool(vis[0] or vis[1])
            mask[1] = mask[1] or bool(expr[0] or expr[2])
            self._activate(mask)
        if interp is None:
            interp = self._keys[frame].interp if frame in self._keys else "linear"
        key = Key(frame, values, mask, vis, expr, interp)
        self.put(key)
        return key

    def delete(self, frame: int) -> Key:
        key = self[frame]
        del self._keys[key.frame]
        return key

    def move(self, frames: Iterable[int], delta: int) -> list[int]:
        """Shift the keys at ``frames`` by ``delta`` frames together; refuses to land on a key that
        does not move or before frame 0. Returns the new frames in the order given."""
        frames = [int(f) for f in frames]
        for f in frames:
            self[f]  # noqa: B018  (raises KeyframeError naming a missing key)
        moving = set(frames)
        targets = [f + delta for f in frames]
        for f, t in zip(frames, targets):
            if t < 0:
                raise KeyframeError(f"moving the key at frame {f} by {delta} would put it at frame {t}, before 0")
            if t in self._keys and t not in moving:
                raise KeyframeError(f"moving the key at frame {f} by {delta} would land on the key at frame {t}")
        picked = {f: self._keys.pop(f) for f in frames}
        for f, t in zip(frames, targets):
            picked[f].frame = t
            self._keys[t] = picked[f]
        self.length = max(self.length, max(targets, default=0) + 1)
        return targets

    def set_interp(self, frame: int, interp: str) -> str:
        key = self[frame]
        if interp not in INTERPOLATIONS:
            raise KeyframeError(f"key at frame {frame}: interpolation {interp!r} is not one of {INTERPOLATIONS}")
        old, key.interp = key.interp, interp
        return old

    def set_value(self, frame: int, fap_number: int, value: int) -> tuple[int, bool]:
        """Set one low-level FAP of the key at ``frame`` (and transmit it); returns the old (value, masked)."""
        if not 3 <= fap_number <= N_FAPS:
            raise KeyframeError(f"key at frame {frame}: FAP {fap_number} is not a low-level FAP (3..{N_FAPS})")
        key = self[frame]
        i = fap_number - 1
        old = (int(key.values[i]), bool(key.mask[i]))
        one = np.zeros(N_FAPS, bool)
        one[i] = True
        self._activate(one)
        key.values[i] = int(round(value))
        key.mask[i] = True
        return old

    def _activate(self, mask: np.ndarray) -> None:
        """FAPs that start being transmitted become transmitted by every key, each with the value the
        animation shows there now, so one key's edit does not change what the other keys show."""
        new = np.asarray(mask, bool) & ~self.active_mask()
        if not new.any() or not self._keys:
            return
        _, vals, _, vis, expr = self._held()
        for j, k in enumerate(self.keys()):
            k.values[new] = np.rint(vals[j][new]).astype(np.int64)
            k.mask[new] = True
            if new[0]:
                k.viseme[:] = vis[j]
            if new[1]:
                k.expression[:] = expr[j]

    def deactivate(self, mask: np.ndarray) -> None:
        """Undo of an activation: no key transmits the FAPs in ``mask`` any more."""
        m = np.asarray(mask, bool)
        for k in self._keys.values():
            k.mask[m] = False

    def restore_value(self, frame: int, fap_number: int, value: int, masked: bool) -> None:
        key = self[frame]
        key.values[fap_number - 1] = value
        key.mask[fap_number - 1] = masked

    # ----------------------------------------------------------------- evaluation
    def _held(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per key, in frame order: frames, held values (n, 68) float, masks, held viseme, expression."""
        keys = self.keys()
        x = np.array([k.frame for k in keys], np.int64)
        vals = np.zeros((len(keys), N_FAPS))
        masks = np.array([k.mask for k in keys], bool).reshape(len(keys), N_FAPS)
        vis = np.zeros((len(keys), 4), np.int64)
        expr = np.zeros((len(keys), 6), np.int64)
        last = np.zeros(N_FAPS)
        last_v = np.zeros(4, np.int64)
        last_e = np.zeros(6, np.int64)
        for j, k in enumerate(keys):
            last = np.where(k.mask, k.values, last)
            last[:2] = 0
            vals[j] = last
            if k.mask[0]:
                last_v = k.viseme.copy()
            if k.mask[1]:
                last_e = k.expression.copy()
            vis[j], expr[j] = last_v, last_e
        return x, vals, masks, vis, expr

    def to_sequence(self, length: int | None = None) -> FapSequence:
        """Every frame 0..length-1 of the animation (default: the track's length)."""
        n = self.length if length is None else int(length)
        seq = FapSequence.empty(n, self.fps, self.name)
        if not self._keys or n == 0:
            return seq
        keys = self.keys()
        x, vals, masks, vis, expr = self._held()
        interps = [k.interp for k in keys]
        t = np.arange(n)
        # index of the key at or before each frame (-1 before the first key)
        j = np.searchsorted(x, t, side="right") - 1
        before = j < 0
        after = j >= len(x) - 1
        jj = np.clip(j, 0, len(x) - 1)
        jn = np.clip(j + 1, 0, len(x) - 1)
        out = vals[jj].copy()
        out[before] = vals[0]
        inside = ~before & ~after
        kinds = np.array(interps)[jj]
        step = inside & (kinds == "step")
        u = np.zeros(n)
        if inside.any():
            h = (x[jn] - x[jj]).astype(np.float64)
            u[inside] = (t[inside] - x[jj[inside]]) / h[inside]
            m = _tangents(x, vals)
            smooth = (kinds == "smooth") & inside
            lin = inside & ~smooth & ~step  # step frames keep vals[jj]
            uu = u[:, None]
            v0, v1 = vals[jj], vals[jn]
            out[lin] = (v0 + uu * (v1 - v0))[lin]
            if smooth.any():
                h00 = 2 * uu**3 - 3 * uu**2 + 1
                h10 = uu**3 - 2 * uu**2 + uu
                h01 = -2 * uu**3 + 3 * uu**2
                h11 = uu**3 - uu**2
                hh = h[:, None]
                herm = h00 * v0 + h10 * hh * m[jj] + h01 * v1 + h11 * hh * m[jn]
                out[smooth] = herm[smooth]
        seq.values[:] = np.rint(out).astype(np.int64)
        seq.values[:, :2] = 0
        mk = masks[jj].copy()
        between = inside & (t != x[jj]) & ~step
        mk[between] |= masks[jn][between]
        seq.mask[:] = mk
        # high-level fields: hold, interpolate blend / intensities when the selects agree
        w = u.copy()
        smooth_hl = (kinds == "smooth") & inside
        w[smooth_hl] = 3 * u[smooth_hl] ** 2 - 2 * u[smooth_hl] ** 3
        w[step] = 0.0
        v0, v1 = vis[jj].astype(np.float64), vis[jn].astype(np.float64)
        seq.viseme[:] = vis[jj]
        same_v = inside & (vis[jj][:, 0] == vis[jn][:, 0]) & (vis[jj][:, 1] == vis[jn][:, 1])
        seq.viseme[same_v, 2] = np.rint(v0[same_v, 2] + w[same_v] * (v1[same_v, 2] - v0[same_v, 2])).astype(np.int64)
        e0, e1 = expr[jj].astype(np.float64), expr[jn].astype(np.float64)
        seq.expression[:] = expr[jj]
        same_e = inside & (expr[jj][:, 0] == expr[jn][:, 0]) & (expr[jj][:, 2] == expr[jn][:, 2])
        for c in (1, 3):
            seq.expression[same_e, c] = np.rint(
                e0[same_e, c] + w[same_e] * (e1[same_e, c] - e0[same_e, c])
            ).astype(np.int64)
        # different selects (none -> a viseme, joy -> sadness): a cross-fade of the two keys' weights
        for i in np.nonzero(inside & ~step & ~same_v & (t != x[jj]))[0]:
            seq.viseme[i, :3] = _mix_viseme(vis[jj[i]], vis[jn[i]], w[i], vis[jj[i]])
        for i in np.nonzero(inside & ~step & ~same_e & (t != x[jj]))[0]:
            seq.expression[i, :4] = _mix_expression(expr[jj[i]], expr[jn[i]], w[i], expr[jj[i]])
        on_key = np.isin(t, x)
        seq.viseme[~on_key, 3] = 0
        seq.expression[~on_key, 4:] = 0
        return seq

    def evaluate(self, frame: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The (values68, viseme4, expression6) at one frame."""
        seq = self.to_sequence(max(self.length, int(frame) + 1))
        return seq.values[frame], seq.viseme[frame], seq.expression[frame]

    # ----------------------------------------------------------------- conversions
    @classmethod
    def from_sequence(cls, seq: FapSequence) -> "KeyTrack":
        """A key at every stored frame (by frame number, relative to the first): linear, or step before a
        gap in the frame numbers (the skipped frames repeat the frame before, as a decoder shows them)."""
        n = len(seq)
        numbers = seq.frame_numbers - (seq.frame_numbers[0] if n else 0)
        length = int(numbers[-1]) + 1 if n else 1
        track = cls(length, seq.fps, seq.name)
        for i in range(n):
            f = int(numbers[i])
            gap = i + 1 < n and numbers[i + 1] - numbers[i] > 1
            track._keys[f] = Key(f, seq.values[i], seq.mask[i], seq.viseme[i], seq.expression[i],
                                 "step" if gap else "linear")
        return track

    def to_dict(self) -> dict[str, Any]:
        """Versioned JSON-ready form; only transmitted values are stored."""
        keys = []
        for k in self.keys():
            d: dict[str, Any] = {
                "frame": k.frame,
                "interp": k.interp,
                "faps": {str(i + 1): int(k.values[i]) for i in range(2, N_FAPS) if k.mask[i]},
            }
            if k.mask[0]:
                d["viseme"] = k.viseme.tolist()
            if k.mask[1]:
                d["expression"] = k.expression.tolist()
            keys.append(d)
        return {
            **TRACK_FILE.header(),
            "name": self.name,
            "fps": str(self.fps),
            "length": self.length,
            "keys": keys,
        }

    @classmethod
    def from_dict(cls, data: Any, where: str = "track") -> "KeyTrack":
        """Validate and load :meth:`to_dict`'s form; errors name the place (``where``, key index, field)."""

        def fail(msg: str) -> KeyframeError:
            return KeyframeError(f"{where}: {msg}")

        TRACK_FILE.check(data, where, KeyframeError)
        try:
            track = cls(int(data["length"]), Fraction(str(data["fps"])), str(data.get("name", "untitled")))
        except (KeyError, ValueError, ZeroDivisionError) as e:
            raise fail(f"bad or missing length/fps ({e})") from None
        if not isinstance(data.get("keys"), list):
            raise fail("'keys' must be a list")
        for n, kd in enumerate(data["keys"]):
            at = f"keys[{n}]"
            if not isinstance(kd, dict) or not isinstance(kd.get("frame"), int):
                raise fail(f"{at}: expected an object with an integer 'frame'")
            values = np.zeros(N_FAPS, np.int64)
            mask = np.zeros(N_FAPS, bool)
            faps = kd.get("faps", {})
            if not isinstance(faps, dict):
                raise fail(f"{at}.faps: expected an object of FAP number -> value")
            for num, v in faps.items():
                if not (str(num).isdigit() and 3 <= int(num) <= N_FAPS) or not isinstance(v, int):
                    raise fail(f"{at}.faps[{num!r}]: expected FAP 3..{N_FAPS} -> integer, found {v!r}")
                values[int(num) - 1] = v
                mask[int(num) - 1] = True
            vis = np.zeros(4, np.int64)
            expr = np.zeros(6, np.int64)
            for name, arr, size, col in (("viseme", vis, 4, 0), ("expression", expr, 6, 1)):
                if name in kd:
                    v = kd[name]
                    if not (isinstance(v, list) and len(v) == size and all(isinstance(x, int) for x in v)):
                        raise fail(f"{at}.{name}: expected {size} integers, found {v!r}")
                    arr[:] = v
                    mask[col] = True
            try:
                key = Key(kd["frame"], values, mask, vis, expr, kd.get("interp", "linear"))
            except KeyframeError as e:
                raise fail(f"{at}: {e}") from None
            if key.frame in track._keys:
                raise fail(f"{at}: a second key at frame {key.frame}")
            track.put(key)
        return track


def low_level_names() -> list[str]:
    """'3 open_jaw' ... for pickers."""
    return [f"{f.number} {f.name}" for f in FAPS[2:]]


def reduce_keys(track: KeyTrack, tolerance: float = 1.0, relative: float = 0.02) -> KeyTrack:
    """The fewest linear keys that reproduce ``track`` within ``tolerance`` FAPU at every frame (curve
    decimation, as animation tools offer it for baked or captured curves): a dense stream opened as a key
    per frame becomes keys only where the curves bend.

    Douglas-Peucker over all channels at once: a span between two kept frames is split at its worst frame
    while linear interpolation misses any transmitted FAP, viseme blend or expression intensity by more
    than its tolerance: ``tolerance`` FAPU, or ``relative`` of that channel's own spread over the track
    when that is more (captured streams carry sensor noise, and angles count in 1e-5 rad). A span whose
    viseme or expression selects change, or a frame setting ``def`` / ``init_face``, keeps its frames.
    Every kept key transmits what the track transmits anywhere.
    """
    if len(track) < 3:
        return track.copy()
    seq = track.to_sequence()
    n = len(seq)
    active = track.active_mask()
    vals = seq.held().values.astype(np.float64)
    hl = np.concatenate([seq.viseme[:, 2:3], seq.expression[:, 1:2], seq.expression[:, 3:4]], axis=1).astype(float)
    sel = np.concatenate([seq.viseme[:, :2], seq.expression[:, [0, 2]]], axis=1)
    cols = np.concatenate([vals[:, active], hl], axis=1)
    tol = np.maximum(float(tolerance), float(relative) * np.ptp(cols, axis=0)) if n else np.zeros(0)
    flagged = (seq.viseme[:, 3] != 0) | (seq.expression[:, 4] != 0) | (seq.expression[:, 5] != 0)
    first = min(track.frames)
    keep = {first, n - 1} | {int(f) for f in np.nonzero(flagged)[0] if f >= first}
    stack = sorted(keep)
    spans = list(zip(stack[:-1], stack[1:]))
    while spans:
        a, b = spans.pop()
        if b - a < 2:
            continue
        changed = (sel[a + 1:b] != sel[a]).any(axis=1)
        if changed.any():  # a change of selects inside the span: keys on both sides of it (no cross-fade)
            worst = a + 1 + int(np.argmax(changed))
            if worst - 1 > a:
                keep.add(worst - 1)
                spans += [(a, worst - 1), (worst - 1, worst), (worst, b)]
                keep.add(worst)
                continue
        else:
            u = (np.arange(a + 1, b) - a) / (b - a)
            guess = np.rint(cols[a] + u[:, None] * (cols[b] - cols[a]))
            if (sel[b] != sel[a]).any():  # other selects at b cross-fade: keep b's neighbour exact
                guess[:, -3:] = np.inf
            err = (np.abs(guess - cols[a + 1:b]) / tol).max(axis=1, initial=0.0)
            if err.max(initial=0.0) <= 1.0:
                continue
            worst = a + 1 + int(np.argmax(err))
        keep.add(worst)
        spans += [(a, worst), (worst, b)]
    out = KeyTrack(track.length, track.fps, track.name)
    mask = active.copy()
    mask[0] = mask[0] or bool(seq.mask[:, 0].any())
    mask[1] = mask[1] or bool(seq.mask[:, 1].any())
    for f in sorted(keep):
        v = np.rint(vals[f]).astype(np.int64)
        out._keys[f] = Key(f, v, mask, seq.viseme[f], seq.expression[f], "linear")
    return out
