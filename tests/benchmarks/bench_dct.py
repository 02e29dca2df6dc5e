"""Benchmark: rate-distortion of DCT vs predictive mode, bit savings at equal error, and decode speed.

For each Xface fixture (../shared/fixtures/xface-fap, skipped when absent) and three synthetic sequences
(codec.dct.synthetic, seed 100: not the seeds the tables were designed on), it prints
* a table of bits/frame and RMS error for predictive mode at fap_quant 1, 2, 4, 8, 16 and DCT mode at FAP_SCALE
  indices 3..23 (scales 0.5..16); RMS error = codec.dct.stream.normalised_rms (error / QP over sent FAPs 3..68);
* the DCT mode's bits at each predictive point's RMS error (log-log interpolation on the DCT curve) and the
  saving, 1 - DCT bits / predictive bits;
* what ``--mode auto`` writes at each predictive quantiser (codec.dct.auto.choose): bits/frame and the mode;
* decode speed of both modes (frames/s, best of --repeat runs, codec.bitstream.decode);
and writes the curves as docs/img/rd_curves.png (needs matplotlib; without it, only the tables).

    python tests/benchmarks/bench_dct.py [--repeat 7] [--png docs/img/rd_curves.png]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from codec import bitstream  # noqa: E402
from codec.dct import auto as dct_auto  # noqa: E402
from codec.dct import stream as dct  # noqa: E402
from codec.dct.synthetic import KINDS, synthetic  # noqa: E402
from codec.dct.tables import FAP_SCALE  # noqa: E402
from codec.fapfile import read_fap  # noqa: E402
from codec.sequence import FapSequence  # noqa: E402

FIXTURES = ROOT.parent / "shared" / "fixtures" / "xface-fap"
PRED_QUANTS = (1, 2, 4, 8, 16)
DCT_INDICES = (3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23)


def sequences():
    out = [(p.stem, read_fap(p)) for p in sorted(FIXTURES.glob("*.fap"))] if FIXTURES.is_dir() else []
    out += [(f"synthetic-{k}", synthetic(k, 400, seed=100)) for k in KINDS]
    a, b = synthetic("smooth", 192, seed=100), synthetic("blinks", 208, seed=100)
    mix = FapSequence.empty(400, name="smooth+blinks")
    mix.mask[:192], mix.values[:192] = a.mask, a.values
    mix.mask[192:], mix.values[192:] = b.mask, b.values
    out.append(("synthetic-smooth+blinks", mix))
    return out


def curve(seq, mode: str, settings) -> list[tuple[float, float, bytes]]:
    """(bits/frame, RMS, data) per setting."""
    pts = []
    for s in settings:
        data = bitstream.encode(seq, quant=s) if mode == "predictive" else dct.encode(seq, scale_index=s)
        rms = dct_auto.normalised_rms(seq, bitstream.decode(data))
        pts.append((len(data) * 8 / len(seq), rms, data))
    return pts


def bits_at(rms: float, pts) -> float | None:
    """DCT bits/frame at ``rms`` by log-log interpolation between the two DCT points around it; None outside."""
    pts = sorted((r, b) for b, r, _ in pts if r > 0)
    for (r0, b0), (r1, b1) in zip(pts, pts[1:]):
        if r0 <= rms <= r1:
            if r1 == r0:
                return min(b0, b1)
            u = (np.log(rms) - np.log(r0)) / (np.log(r1) - np.log(r0))
            return float(np.exp(np.log(b0) + u * (np.log(b1) - np.log(b0))))
    return None


def decode_fps(streams: list[bytes], n: int, repeat: int) -> list[float]:
    """Frames/s of each stream, best of ``repeat`` rounds; the streams take turns within a round, so that a
    change in the machine's load hits them alike."""
    best = [float("inf")] * len(streams)
    for _ in range(repeat):
        for i, data in enumerate(streams):
            t = time.perf_counter()
            bitstream.decode(data)
            best[i] = min(best[i], time.perf_counter() - t)
    return [n / b for b in best]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--png", default=str(ROOT / "docs" / "img" / "rd_curves.png"))
    args = ap.parse_args()

    results = {}
    print("rate-distortion: bits/frame and RMS error (error/QP over sent FAPs 3..68)")
    print(f"{'sequence':24s} {'mode':10s} {'setting':>12s} {'bits/frame':>10s} {'RMS':>7s}")
    for name, seq in sequences():
        pred = curve(seq, "predictive", PRED_QUANTS)
        dctc = curve(seq, "dct", DCT_INDICES)
        results[name] = (seq, pred, dctc)
        for q, (b, r, _) in zip(PRED_QUANTS, pred):
            print(f"{name:24s} {'predictive':10s} {'q ' + str(q):>12s} {b:10.1f} {r:7.3f}")
        for i, (b, r, _) in zip(DCT_INDICES, dctc):
            print(f"{name:24s} {'dct':10s} {f'scale {FAP_SCALE[i]:g}':>12s} {b:10.1f} {r:7.3f}")

    print("\nDCT bits at predictive mode's RMS error (saving = 1 - DCT/predictive; '-' outside the DCT curve)")
    print(f"{'sequence':24s} " + " ".join(f"{'q ' + str(q):>14s}" for q in PRED_QUANTS) + f" {'mean':>7s}")
    for name, (_seq, pred, dctc) in results.items():
        cells, savings = [], []
        for b, r, _ in pred:
            d = bits_at(r, dctc)
            if d is None:
                cells.append(f"{'-':>14s}")
            else:
                savings.append(1 - d / b)
                cells.append(f"{d:6.1f} ({100 * (1 - d / b):+4.0f}%)")
        mean = f"{100 * np.mean(savings):6.1f}%" if savings else "      -"
        print(f"{name:24s} " + " ".join(cells) + f" {mean}")

    print("\n--mode auto: bits/frame and the mode written, at each predictive quantiser (predictive bits/frame)")
    print(f"{'sequence':24s} " + " ".join(f"{'q ' + str(q):>22s}" for q in PRED_QUANTS))
    for name, (seq, pred, _dctc) in results.items():
        cells = []
        for q, (b, _r, _) in zip(PRED_QUANTS, pred):
            c = dct_auto.choose(seq, quant=q)
            cells.append(f"{len(c.data) * 8 / len(seq):6.1f} {c.mode:10s}({b:5.1f})")
        print(f"{name:24s} " + " ".join(f"{x:>22s}" for x in cells))

    print(f"\ndecode speed, frames/s (best of {args.repeat}), at predictive q 1 / DCT scale 1 and q 4 / scale 4")
    print(f"{'sequence':24s} {'pred q1':>9s} {'dct s1':>9s} {'pred q4':>9s} {'dct s4':>9s}")
    for name, (seq, pred, dctc) in results.items():
        f = decode_fps([pred[PRED_QUANTS.index(1)][2], dctc[DCT_INDICES.index(7)][2],
                        pred[PRED_QUANTS.index(4)][2], dctc[DCT_INDICES.index(15)][2]], len(seq), args.repeat)
        print(f"{name:24s} " + " ".join(f"{x:9.0f}" for x in f))

    try:
        import matplotlib  # noqa: PLC0415

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # noqa: PLC0415
        from matplotlib import ticker  # noqa: PLC0415
    except ImportError:
        print("\nmatplotlib not installed: no plot")
        return
    names = list(results)
    cols = 4
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.2 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names):
        _seq, pred, dctc = results[name]
        ax.plot([r for _b, r, _ in pred], [b for b, _r, _ in pred], "o-", label="predictive")
        ax.plot([r for _b, r, _ in dctc], [b for b, _r, _ in dctc], "s-", label="DCT (project tables)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(ticker.FormatStrFormatter("%g"))
            axis.set_minor_formatter(ticker.NullFormatter())
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("RMS error (QP units)")
        ax.set_ylabel("bits/frame")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.suptitle("FBA Studio: rate-distortion of predictive vs DCT mode (tests/benchmarks/bench_dct.py)")
    fig.tight_layout()
    Path(args.png).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.png, dpi=80)
    print(f"\nwrote {args.png}")


if __name__ == "__main__":
    main()
