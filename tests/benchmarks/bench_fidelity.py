"""How close the muscle model comes to real facial motion: the ICT-FaceKit expression shapes, fitted.

Run: ``python tests/benchmarks/bench_fidelity.py [--kit DIR] [--budget S] [--hold-out-each] [--no-figures]``.
For each shape of the kit in DIR (default ``../shared/fixtures/ict-facekit``; any ``*.obj`` there but the
neutral head) it prints the relative residual (‖fit − target‖ / ‖target − neutral‖ over the skin) and the
rms in mm with the rig `build_rig` makes, and with the rig tuned to all the shapes (`muscles.fidelity.tune`).
``--hold-out-each`` also tunes once per shape on the others and prints that shape's held-out residual: what
the tuning is worth on a shape it never saw. Figures (neutral | target | fit with the tuned rig | error heat
map) go to ``docs/img/fidelity_<shape>.png``. Targets of issue 12: tuned residual ≤ 0.35 on each of the
five fixture shapes, median ≤ 0.30.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
KIT = ROOT.parent / "shared" / "fixtures" / "ict-facekit"
IMG = ROOT / "docs" / "img"
TILE = (360, 440)


def heat_rgb(error: np.ndarray, top: float) -> np.ndarray:
    """viridis colours for errors 0..top mm (matplotlib is a benchmark-only dependency)."""
    from matplotlib import colormaps  # noqa: PLC0415

    return (colormaps["viridis"](np.clip(error / top, 0.0, 1.0))[:, :3] * 255).astype(np.uint8)


def figure(face, neutral, target, fit, error, title: str, path: Path) -> None:
    from PIL import Image, ImageDraw  # noqa: PLC0415

    from muscles.render import FaceRenderer  # noqa: PLC0415

    top = max(float(np.percentile(error[error > 0], 99.5)) if (error > 0).any() else 1.0, 0.5)
    with FaceRenderer(face, TILE) as r:
        tiles = [r.render(neutral), r.render(target), r.render(fit)]
        r.set_colors(heat_rgb(error, top))
        tiles.append(r.render(fit))
    labels = ["neutral", "target (scan)", "fit (tuned rig)", f"error 0..{top:.1f} mm"]
    img = Image.fromarray(np.hstack(tiles))
    draw = ImageDraw.Draw(img)
    for i, text in enumerate(labels):
        draw.text((i * TILE[0] + 8, 8), text, fill=(20, 20, 20))
    draw.text((8, TILE[1] - 18), title, fill=(20, 20, 20))
    path.parent.mkdir(parents=True, exist_ok=True)
    img.save(path)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--kit", type=Path, default=KIT)
    ap.add_argument("--budget", type=float, default=600.0, help="seconds per tuning run")
    ap.add_argument("--hold-out-each", action="store_true", help="also tune without each shape, report it")
    ap.add_argument("--no-figures", action="store_true")
    args = ap.parse_args()
    if not (args.kit / "generic_neutral_mesh.obj").is_file():
        print(f"ICT-FaceKit files not found in {args.kit}: nothing to measure")
        return 1
    os.environ.setdefault("FBA_STUDIO_DATA", str(args.kit))
    from muscles.deform import Deformer  # noqa: PLC0415
    from muscles.fidelity.fit import Fitter, load_target  # noqa: PLC0415
    from muscles.fidelity.tune import Tuner  # noqa: PLC0415
    from muscles.rig_build import load_face_and_rig  # noqa: PLC0415

    face, rig = load_face_and_rig("ict-facekit")
    names = sorted(p.stem for p in args.kit.glob("*.obj") if p.stem != "generic_neutral_mesh")
    targets = {n: load_target(args.kit / f"{n}.obj", face) for n in names}
    built = Fitter(Deformer(face, rig))
    t0 = time.monotonic()
    before = {n: built.fit(t) for n, t in targets.items()}
    t_fit = (time.monotonic() - t0) / len(names)
    tuner = Tuner(face, rig, targets)
    report = tuner.run(budget_s=args.budget)
    after = report.end
    held: dict[str, float] = {}
    if args.hold_out_each:
        for n in names:
            t = Tuner(face, rig, targets)
            rep = t.run(train=[m for m in names if m != n], budget_s=args.budget)
            held[n] = rep.after[rep.names.index(n)]
    print(f"ICT-FaceKit, {face.n_vertices} vertices, skin {int(built.skin.sum())}; {len(names)} shapes; "
          f"one fit {t_fit:.1f} s; tuning {report.seconds:.0f} s, {report.evaluations} evaluations")  # fmt: skip
    print("where the built rig's error is: share of ‖target − neutral‖² left unexplained, per axis x, y, z; and the")
    print("relative residual without the FAP ranges (the ranges are not what limits the fit if it is close)")
    for n in names:
        d = (targets[n] - face.points)[built.skin_ids]
        e = (before[n].points - targets[n])[built.skin_ids]
        share = (e**2).sum(axis=0) / (d**2).sum()
        print(f"  {n:14s} x {share[0]:.3f}  y {share[1]:.3f}  z {share[2]:.3f}   "
              f"unbounded {built.relative_linear(targets[n], bounded=False):.3f}")  # fmt: skip
    head = "| shape | built: relative | built: rms mm | tuned: relative | tuned: rms mm |"
    head += " held out: relative |" if held else ""
    print(head)
    print("|---" * (head.count("|") - 1) + "|")
    for n in names:
        row = f"| {n} | {before[n].relative:.3f} | {before[n].rms_mm:.2f} | {after[n].relative:.3f} | "
        row += f"{after[n].rms_mm:.2f} |" + (f" {held[n]:.3f} |" if held else "")
        print(row)
    med_b = float(np.median([before[n].relative for n in names]))
    med_a = float(np.median([after[n].relative for n in names]))
    line = f"| median | {med_b:.3f} | | {med_a:.3f} | |"
    print(line + (f" {float(np.median(list(held.values()))):.3f} |" if held else ""))
    print("tuned sizes: " + ", ".join(f"{label} x{f:.2f}" for label, f in report.changes))
    if not args.no_figures:
        for n in names:
            figure(face, face.points, targets[n], after[n].points, after[n].error,
                   f"{n}: relative {before[n].relative:.2f} built, {after[n].relative:.2f} tuned",
                   IMG / f"fidelity_{n}.png")  # fmt: skip
        print(f"figures: {IMG}/fidelity_<shape>.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
