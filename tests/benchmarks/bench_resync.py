"""Resync on damaged streams (issue 17): how many frames come back at their own frame number.

    python tests/benchmarks/bench_resync.py [SEED]

For each Xface fixture (../shared/fixtures/xface-fap, skipped when absent), encoded with start codes at fap_quant
1 and 4, three damaged copies each (1-30 random bytes overwritten at a random place) are decoded with resync,
one frame per plane (fill_skipped=False). A frame counts as recovered when its frame number exists in the source
and every masked value is within qstep/2 of the source frame of that number. Prints one line per encoder setting.
"""

from __future__ import annotations

import os
import random
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from codec.bitstream import decode_full, encode  # noqa: E402
from codec.bitstream_syntax import qstep  # noqa: E402
from codec.fapfile import read_fap  # noqa: E402

FIXTURES = ROOT.parent / "shared" / "fixtures" / "xface-fap"
SETTINGS = {  # name: encode options
    "default, start codes (I every 25 = 1 s)": {"start_codes": True},
    "default, start codes, I every 10": {"start_codes": True, "intra_period": 10},
    "plain, start codes (no time codes)": {"start_codes": True, "policy": "plain"},
}


def main() -> None:
    files = sorted(FIXTURES.glob("*.fap"))
    if not files:
        print(f"no fixtures at {FIXTURES}: nothing to measure")
        return
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 17
    print(f"load: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; seed {seed}; {len(files)} fixtures")
    for name, options in SETTINGS.items():
        rng = random.Random(seed)
        streams = frames = right = wrong = events = reported = placed = 0
        for f in files:
            seq = read_fap(f).held()
            for quant in (1, 4):
                data = encode(seq, quant=quant, **options)
                bound = np.array([qstep(i, quant) // 2 for i in range(68)])
                for _ in range(3):
                    buf = bytearray(data)
                    at = rng.randrange(40, len(buf) - 10)
                    for i in range(at, min(at + rng.randint(1, 30), len(buf) - 6)):
                        buf[i] = rng.randrange(256)
                    res = decode_full(bytes(buf), resync=True, fill_skipped=False)
                    out = res.sequence
                    streams += 1
                    frames += len(seq)
                    events += len(res.events)
                    reported += res.frames_lost
                    placed += sum(e.placed_by == "time code" for e in res.events)
                    for j, fn in enumerate(out.frame_numbers):
                        m = out.mask[j]
                        ok = fn < len(seq) and (np.abs(out.values[j] - seq.values[fn])[m] <= bound[m]).all()
                        right += bool(ok)
                        wrong += not ok
        print(f"{name}: {streams} damaged streams, {frames} frames: {right} ({100 * right / frames:.1f}%) back at "
              f"their own frame number, {wrong} wrong or misplaced; {events} losses, {placed} placed by a time "
              f"code, {reported} frames reported lost")


if __name__ == "__main__":
    main()
