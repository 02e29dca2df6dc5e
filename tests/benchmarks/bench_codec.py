"""Benchmark of the predictive-mode FBA codec on the Xface fixtures (not a test: prints its figures).

    python tests/benchmarks/bench_codec.py [--repeat N] [--fixtures DIR]

For each fixture, quant 1, 2, 4, 8 and both policies (plus the default policy held to an I-plane every 25 frames,
for an honest like-for-like view): bits/frame, kbit/s at the file's frame rate, RMS and max error in FAPU over
the sent low-level values, encode and decode frames per CPU second (best of N runs, one core, pure Python).
Then per quant the mean bits/frame of each policy over the fixtures and the default policy's saving.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from codec.bitstream import decode, encode, fill_skipped  # noqa: E402
from codec.fapfile import read_fap  # noqa: E402

VARIANTS = (("plain", {"policy": "plain"}), ("default", {"policy": "default"}),
            ("default/25", {"policy": "default", "intra_period": 25}))


def _best(fn, arg, kwargs: dict, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.process_time()  # CPU time of this process: less disturbed by other jobs on a shared machine
        out = fn(arg, **kwargs)
        best = min(best, time.process_time() - t)
    return best, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--fixtures", default=str(ROOT.parent / "shared" / "fixtures" / "xface-fap"))
    args = ap.parse_args()
    files = sorted(Path(args.fixtures).glob("*.fap"))
    if not files:
        print(f"no fixtures in {args.fixtures}")
        return 1
    seqs = [(f.name, read_fap(f)) for f in files]
    print(f"{'file':14s} {'q':>2s} {'policy':10s} {'bits/frame':>10s} {'kbit/s':>7s} {'rms err':>8s} {'max err':>8s} "
          f"{'enc f/s':>8s} {'dec f/s':>8s}")
    summary: dict[tuple[int, str], list[float]] = {}
    speed: dict[tuple[int, str], list[tuple[int, float, float]]] = {}
    for q in (1, 2, 4, 8):
        for name, seq in seqs:
            span = int(seq.frame_numbers[-1] - seq.frame_numbers[0] + 1)
            for label, kw in VARIANTS:
                te, data = _best(encode, seq, dict(kw, quant=q), args.repeat)
                td, out = _best(decode, data, {}, args.repeat)
                full = fill_skipped(out)
                err = np.where(seq.mask, full.values - seq.values, 0)[:, 2:][seq.mask[:, 2:]]
                bpf = len(data) * 8 / span
                kbps = len(data) * 8 / (span / float(seq.fps)) / 1000
                rms = float(np.sqrt(np.mean(err.astype(float) ** 2))) if err.size else 0.0
                mx = int(np.abs(err).max()) if err.size else 0
                print(f"{name:14s} {q:2d} {label:10s} {bpf:10.1f} {kbps:7.2f} {rms:8.2f} {mx:8d} "
                      f"{len(seq) / te:8.0f} {len(seq) / td:8.0f}")
                summary.setdefault((q, label), []).append(bpf)
                speed.setdefault((q, label), []).append((len(seq), te, td))
        print()
    print("mean over the fixtures (saving relative to plain):")
    for q in (1, 2, 4, 8):
        plain = float(np.mean(summary[(q, "plain")]))
        parts = []
        for label, _ in VARIANTS:
            m = float(np.mean(summary[(q, label)]))
            frames = sum(s[0] for s in speed[(q, label)])
            enc = frames / sum(s[1] for s in speed[(q, label)])
            dec = frames / sum(s[2] for s in speed[(q, label)])
            parts.append(f"{label} {m:6.1f} b/f ({100 * (1 - m / plain):5.1f}%) enc {enc:5.0f} dec {dec:5.0f} f/s")
        print(f"  quant {q}: " + " | ".join(parts))
    return 0


if __name__ == "__main__":
    sys.exit(main())
