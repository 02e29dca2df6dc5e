"""Make the bundled sample sequences in assets/samples/ (deterministic; run from the repo root).

    python tools/make_samples.py

talking.fap     "hello, fba studio" as viseme transitions (FAP 1) with jaw motion, 25 fps
expressions.fap joy rising and fading, then surprise and sadness blended (FAP 2), 25 fps
blinks_head.fap eyelid blinks (FAPs 19-22) with a slow head nod and turn (FAPs 48-50), 25 fps
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from codec.fapfile import write_fap  # noqa: E402
from codec.faps import fap  # noqa: E402
from codec.sequence import FapSequence  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "assets" / "samples"

# viseme numbers (codec.highlevel.VISEMES) for a short phrase, each held for a few frames
PHRASE = [(0, 4), (8, 4), (11, 5), (8, 4), (13, 6), (0, 3), (2, 4), (1, 4), (10, 6), (7, 5), (4, 3), (14, 5),
          (4, 3), (12, 4), (13, 6), (0, 6)]
JAW_BY_VISEME = {0: 0, 1: 0, 2: 60, 3: 90, 4: 80, 5: 110, 6: 70, 7: 50, 8: 80, 9: 90, 10: 260, 11: 170, 12: 120,
                 13: 220, 14: 140}


def talking() -> FapSequence:
    frames = []
    for i, (vis, hold) in enumerate(PHRASE):
        nxt = PHRASE[i + 1][0] if i + 1 < len(PHRASE) else vis
        for k in range(hold):
            # blend 63 = all select1; the last two frames of each viseme move towards the next one
            blend = 63 if k < hold - 2 else (42 if k == hold - 2 else 21)
            frames.append((vis, nxt, blend))
    seq = FapSequence.empty(len(frames), fps=25, name="talking")
    jaw = fap("open_jaw").index
    for f, (s1, s2, blend) in enumerate(frames):
        seq.mask[f, 0] = True
        seq.viseme[f] = [s1, s2, blend, 0]
        seq.mask[f, jaw] = True
        w = blend / 63
        seq.values[f, jaw] = round(JAW_BY_VISEME[s1] * w + JAW_BY_VISEME[s2] * (1 - w))
    return seq


def expressions() -> FapSequence:
    n = 100
    seq = FapSequence.empty(n, fps=25, name="expressions")
    for f in range(n):
        seq.mask[f, 1] = True
        if f < 40:  # joy rises and fades
            i1 = round(63 * math.sin(math.pi * f / 39))
            seq.expression[f] = [1, i1, 0, 0, 0, 0]
        else:  # surprise fading into sadness
            t = (f - 40) / 59
            seq.expression[f] = [6, round(63 * (1 - t)), 2, round(63 * t), 0, 0]
    return seq


def blinks_head() -> FapSequence:
    n = 125
    seq = FapSequence.empty(n, fps=25, name="blinks_head")
    lids = [fap(k).index for k in ("close_t_l_eyelid", "close_t_r_eyelid", "close_b_l_eyelid", "close_b_r_eyelid")]
    head = [fap(k).index for k in ("head_pitch", "head_yaw", "head_roll")]
    blink_starts = (10, 55, 63, 100)
    for f in range(n):
        seq.mask[f, lids + head] = True
        close = 0.0
        for b in blink_starts:
            if b <= f < b + 6:
                close = max(close, math.sin(math.pi * (f - b) / 5))
        seq.values[f, lids] = [round(1000 * close), round(1000 * close), round(120 * close), round(120 * close)]
        t = f / 25
        seq.values[f, head] = [
            round(6000 * math.sin(2 * math.pi * 0.4 * t)),
            round(12000 * math.sin(2 * math.pi * 0.2 * t)),
            round(3000 * math.sin(2 * math.pi * 0.3 * t + 1.0)),
        ]
    return seq


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for make in (talking, expressions, blinks_head):
        seq = make()
        assert np.all(seq.values >= -(2**31))
        write_fap(seq, OUT / f"{seq.name}.fap")
        print(f"wrote {OUT / (seq.name + '.fap')} ({len(seq)} frames)")


if __name__ == "__main__":
    main()
