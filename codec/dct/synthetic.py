"""Deterministic synthetic FAP sequences: the design data of the DCT tables, and smooth test material.

Why synthetic: the tables must not be fitted to the test fixtures they are then measured on, and the data that
made them must be reproducible by anyone (tools/design_dct_tables.py). Three kinds, each seeded:

* ``smooth``: brows, cheeks, eyeballs and head drifting between random key poses with cosine easing;
* ``speech``: jaw and lips opening once per syllable (4-8 frames at 25 fps, i.e. 3-6 syllables/s), inner and
  outer lips following the jaw with their own small variation;
* ``blinks``: eyelids closing for 4-6 frames every 2-6 s, eyeballs making saccades (2-frame jumps) between
  fixations.

Amplitudes are in FAPU and stay well inside the standard's ranges (a third or less of each FAP's I range).
"""

from __future__ import annotations

import numpy as np

from codec.faps import FAPS, QP
from codec.sequence import FapSequence

KINDS = ("smooth", "speech", "blinks")

_SMOOTH_FAPS = (31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 48, 49, 50)
_LIP_FAPS = (4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60)
_EYELID_FAPS = (19, 20, 21, 22)
_EYEBALL_FAPS = (23, 24, 25, 26)


def _amplitude(number: int, fraction: float) -> float:
    f = FAPS[number - 1]
    return fraction * f.i_range * f.qp


def _eased_keys(rng: np.random.Generator, n_frames: int, amp: float, gap: tuple[int, int]) -> np.ndarray:
    """Random key values every gap[0]..gap[1] frames, joined with cosine easing."""
    t_keys = [0]
    while t_keys[-1] < n_frames:
        t_keys.append(t_keys[-1] + int(rng.integers(gap[0], gap[1] + 1)))
    v_keys = rng.uniform(-amp, amp, len(t_keys))
    t = np.arange(n_frames)
    idx = np.searchsorted(t_keys, t, side="right") - 1
    t0 = np.array(t_keys)[idx]
    t1 = np.array(t_keys)[idx + 1]
    u = (t - t0) / (t1 - t0)
    w = 0.5 - 0.5 * np.cos(np.pi * u)
    return v_keys[idx] * (1 - w) + v_keys[idx + 1] * w


def _smooth(rng: np.random.Generator, n: int, vals: np.ndarray) -> list[int]:
    for num in _SMOOTH_FAPS:
        vals[:, num - 1] = _eased_keys(rng, n, _amplitude(num, 0.25), (10, 40))
    return list(_SMOOTH_FAPS)


def _speech(rng: np.random.Generator, n: int, vals: np.ndarray) -> list[int]:
    jaw = np.zeros(n)
    t = 0
    while t < n:
        d = int(rng.integers(4, 9))
        if rng.random() < 0.85:  # a syllable; else a short pause
            peak = rng.uniform(0.2, 1.0) * _amplitude(3, 0.3)
            seg = np.arange(d)
            jaw[t : t + d] = (peak * np.sin(np.pi * (seg + 0.5) / d))[: n - t]
        t += d
    vals[:, 2] = jaw
    for num in _LIP_FAPS:
        gain = rng.uniform(-0.6, 0.6) * QP[num - 1] / QP[2]
        vals[:, num - 1] = gain * jaw + _eased_keys(rng, n, _amplitude(num, 0.05), (6, 20))
    return [3, *_LIP_FAPS]


def _blinks(rng: np.random.Generator, n: int, vals: np.ndarray) -> list[int]:
    lid = np.zeros(n)
    t = int(rng.integers(10, 60))
    while t < n:
        d = int(rng.integers(4, 7))
        shape = np.sin(np.pi * np.arange(d) / (d - 1)) ** 0.7
        lid[t : t + d] = (shape * _amplitude(19, 0.8))[: n - t]
        t += d + int(rng.integers(50, 150))
    for num in _EYELID_FAPS:
        gain = 1.0 if num <= 20 else -0.3
        vals[:, num - 1] = gain * lid
    gaze = np.zeros((n, 2))
    t = 0
    cur = np.zeros(2)
    while t < n:
        hold = int(rng.integers(8, 40))
        new = rng.uniform(-1, 1, 2) * [_amplitude(23, 0.2), _amplitude(25, 0.2)]
        gaze[t : t + hold] = cur
        if t + hold < n:
            gaze[t + hold] = (cur + new) / 2  # a 2-frame saccade
        cur = new
        t += hold + 1
    vals[:, 22] = vals[:, 23] = gaze[:, 0]
    vals[:, 24] = vals[:, 25] = gaze[:, 1]
    return [*_EYELID_FAPS, *_EYEBALL_FAPS]


def synthetic(kind: str, n_frames: int = 400, seed: int = 0) -> FapSequence:
    """One synthetic sequence of ``kind`` (see KINDS), the same for the same arguments."""
    makers = {"smooth": _smooth, "speech": _speech, "blinks": _blinks}
    if kind not in makers:
        raise ValueError(f"unknown synthetic kind {kind!r}; choose from {', '.join(KINDS)}")
    rng = np.random.default_rng([seed, KINDS.index(kind)])
    seq = FapSequence.empty(n_frames, 25, name=f"synthetic-{kind}-{seed}")
    vals = np.zeros((n_frames, 68))
    used = makers[kind](rng, n_frames, vals)
    seq.values[:] = np.rint(vals).astype(np.int64)
    for num in used:
        seq.mask[:, num - 1] = True
    return seq
