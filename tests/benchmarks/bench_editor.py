"""Benchmark: the real editor window under Xvfb, 1280x800, the built-in face (or ``--face ict-facekit``).

Prints the time from process start to the first rendered frame, and the median and p95 time from a
slider value change to the rendered frame (the slider's valueChanged runs the whole path: undo
command, pose model, resolve, deform, write points, render; `WaitForCompletion` makes sure the GL
work is finished before the clock stops). Targets (2 cores, software GL): start <= 4 s,
median <= 33 ms, p95 <= 50 ms.

    xvfb-run -a -s "-screen 0 1920x1080x24" python tests/benchmarks/bench_editor.py [--frames 200]
        [--face ict-facekit] [--busy] [--profile 30]

``--busy`` keeps one core busy with another process meanwhile (users' machines are never idle).
"""

from __future__ import annotations

import time

T_START = time.perf_counter()

import argparse  # noqa: E402
import cProfile  # noqa: E402
import os  # noqa: E402
import pstats  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--fap", default="open_jaw", help="the FAP whose slider is moved")
    ap.add_argument("--overlays", action="store_true", help="with feature-point, R and ellipse overlays on")
    ap.add_argument("--face", default=None, help="a face file or name (ict-facekit); default: the built-in face")
    ap.add_argument("--busy", action="store_true", help="keep one core busy with another process meanwhile")
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="also print the N functions that take the most time inside the slider changes (cProfile)")
    args = ap.parse_args()
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if args.busy else None
    try:
        run(args)
    finally:
        if busy is not None:
            busy.kill()
            busy.wait()


def run(args: argparse.Namespace) -> None:

    from PySide6.QtCore import QSettings

    from codec.faps import fap
    from editor.scene import load_scene
    from editor.window import MainWindow, application

    t_imports = time.perf_counter() - T_START
    app = application()
    scene = load_scene(args.face)
    t_scene = time.perf_counter() - T_START
    settings = QSettings(str(Path(tempfile.mkdtemp()) / "bench.ini"), QSettings.Format.IniFormat)
    w = MainWindow(scene, settings=settings)
    t_window = time.perf_counter() - T_START
    w.prompt_unsaved = False
    w.resize(1280, 800)
    w.show()
    app.processEvents()
    w.viewport.render()
    w.viewport.plotter.render_window.WaitForCompletion()
    t_first = time.perf_counter() - T_START

    if args.overlays:
        for kind in ("feature_points", "regions", "ellipses"):
            w.set_overlay(kind, True)
    f = fap(args.fap)
    slider = w.fap_panel.rows[f.number].slider
    lo, hi = slider.minimum(), slider.maximum()
    values = np.round(lo + (hi - lo) * (0.5 + 0.5 * np.sin(np.linspace(0, 6 * np.pi, args.frames)))).astype(int)
    values[values == slider.value()] += 1
    rw = w.viewport.plotter.render_window
    times = []
    n0 = w.viewport.render_count
    profiler = cProfile.Profile() if args.profile else None
    slider.sliderPressed.emit()
    for v in values:
        t0 = time.perf_counter()
        if profiler is not None:
            profiler.enable()
        slider.setValue(int(v))
        rw.WaitForCompletion()
        if profiler is not None:
            profiler.disable()
        times.append(time.perf_counter() - t0)
        app.processEvents()
    slider.sliderReleased.emit()
    rendered = w.viewport.render_count - n0
    still = []
    for _ in range(30):  # the GL part alone: render the unchanged scene
        t0 = time.perf_counter()
        w.viewport.plotter._render()
        rw.WaitForCompletion()
        still.append(time.perf_counter() - t0)
    ms = np.array(times) * 1000
    size = w.viewport.plotter.size()
    print(f"load average at the end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (figures are provisional "
          "when it exceeds the core count)")
    print(f"window {w.width()}x{w.height()}, viewport {size.width()}x{size.height()}, "
          f"face {args.face or 'built-in'}, {w.face.n_vertices} vertices, multisamples {rw.GetMultiSamples()}, "
          f"overlays {'on' if args.overlays else 'off'}{', one core kept busy' if args.busy else ''}")
    print(f"start to first frame: {t_first:.2f} s (target <= 4 s): imports {t_imports:.2f} s, face+rig+deformer "
          f"{t_scene - t_imports:.2f} s, window {t_window - t_scene:.2f} s, "
          f"show+first render {t_first - t_window:.2f} s")
    print(f"slider change to rendered frame over {len(ms)} changes ({rendered} renders): "
          f"median {np.median(ms):.1f} ms, p95 {np.percentile(ms, 95):.1f} ms, max {ms.max():.1f} ms "
          "(targets: median <= 33 ms, p95 <= 50 ms)")
    print(f"of which GL: rendering the unchanged scene takes median {np.median(still) * 1000:.1f} ms")
    print(f"undo steps for the whole drag: {w.undo_stack.count()}")
    if profiler is not None:
        print("(timings above include the profiler's own cost)")
        pstats.Stats(profiler).sort_stats("tottime").print_stats(args.profile)
    w.close()


if __name__ == "__main__":
    main()
