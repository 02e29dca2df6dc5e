"""Benchmark: playback of a 25 fps stream in the real editor window (1280x800, default face, Xvfb).

Plays the stream with the timeline's own timer and clock (real time, looping) for a few seconds and
prints the achieved frame rate (frames actually shown per second), the frames dropped to keep time,
and the median / p95 time per shown frame (pose -> resolve -> deform -> write points -> render,
GL finished). Target: 25 fps sustained with the default face (2 cores, software GL).

    xvfb-run -a -s "-screen 0 1920x1080x24" python tests/benchmarks/bench_playback.py [--seconds 8] [FILE]

FILE defaults to the Xface fixture ../shared/fixtures/xface-fap/joy.fap, or assets/samples/*.fap.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def default_stream() -> Path:
    fixture = ROOT.parent / "shared" / "fixtures" / "xface-fap" / "joy.fap"
    if fixture.exists():
        return fixture
    samples = sorted((ROOT / "assets" / "samples").glob("*.fap"))
    if not samples:
        raise SystemExit("no stream to play: pass a .fap or .fba file")
    return samples[0]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("file", nargs="?", type=Path)
    ap.add_argument("--seconds", type=float, default=8.0)
    ap.add_argument("--fps", type=float, default=None, help="override the stream's frame rate")
    ap.add_argument("--hide-panels", action="store_true",
                    help="hide the FAP / high-level / muscle docks (the timeline stays): what the panels cost")
    args = ap.parse_args()
    path = args.file or default_stream()

    import os

    os.environ.setdefault("FBA_STUDIO_RECOVERY_DIR", tempfile.mkdtemp())
    from PySide6.QtCore import QSettings, QTimer

    from editor.window import MainWindow, application

    app = application()
    settings = QSettings(str(Path(tempfile.mkdtemp()) / "bench.ini"), QSettings.Format.IniFormat)
    w = MainWindow(settings=settings)
    w.prompt_unsaved = False
    w.resize(1280, 800)
    w.show()
    app.processEvents()
    if not w.open_file(str(path)):
        raise SystemExit(f"cannot open {path}")
    seq_ctl = w.sequence
    if args.fps:
        seq_ctl.doc.track.fps = type(seq_ctl.doc.track.fps)(args.fps).limit_denominator(1001)
        seq_ctl.doc.touch()
    tl = seq_ctl.timeline
    if args.hide_panels:
        for name, dock in w.docks.items():
            if name != "Timeline":
                dock.hide()
    rw = w.viewport.plotter.render_window
    times: list[float] = []
    original_refresh = w.refresh

    def timed_refresh() -> None:
        t0 = time.perf_counter()
        original_refresh()
        rw.WaitForCompletion()
        times.append(time.perf_counter() - t0)

    w.pose.changed.disconnect(w.refresh)
    w.pose.changed.connect(timed_refresh)
    app.processEvents()
    tl.loop_box.setChecked(True)
    tl.set_playing(True)
    QTimer.singleShot(int(args.seconds * 1000), app.quit)
    app.exec()
    clock = tl.clock
    achieved = clock.achieved_fps()
    tl.set_playing(False)
    ms = np.array(times[1:]) * 1000 if len(times) > 1 else np.zeros(1)
    face = w.face
    print(f"stream: {path.name}, {seq_ctl.doc.length} frames at {seq_ctl.doc.fps:g} fps")
    print(f"face: {len(face.points)} vertices, {len(face.triangles)} triangles; window 1280x800")
    print(f"played {args.seconds:g} s: {clock.shown} frames shown, {clock.dropped} dropped")
    print(f"achieved: {achieved:.1f} fps (target {seq_ctl.doc.fps:g})")
    print(f"refresh per shown frame (resolve, deform, panels, render): median {np.median(ms):.1f} ms, "
          f"p95 {np.percentile(ms, 95):.1f} ms")
    if clock.shown:
        per = args.seconds * 1000 / clock.shown
        print(f"wall time per shown frame: {per:.1f} ms (the rest is Qt painting the window and the X server)")
    w.close()


if __name__ == "__main__":
    main()
