"""Benchmark: playback of a 25 fps stream in the real editor window (1280x800, Xvfb, software GL).

Plays the stream with the timeline's own timer and clock (real time, looping) for a few seconds and
prints the achieved frame rate (frames actually shown per second), the frames dropped to keep time,
and the median / p95 time per shown frame (pose -> resolve -> deform -> write points -> render,
GL finished), with the window and view size, the face and the machine's load. Also the editor's CPU time
per shown frame (all its threads: software GL's too; not the X server's), which a loaded machine changes
far less than the wall-clock figures, so before/after comparisons hold while other work runs. Targets (issue 14):
>= 24 fps on a quiet 2-core machine, >= 20 fps with another process keeping one core busy
(`--busy` starts one: `python3 -c "while True: pass"`), on the built-in face and on the ICT head.

    xvfb-run -a -s "-screen 0 1920x1080x24" python tests/benchmarks/bench_playback.py [--seconds 8]
        [--face ict-facekit] [--busy] [--preview] [--every-frame] [FILE]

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
    ap.add_argument("--face", default=None, help="a face file or name (ict-facekit); default: the built-in face")
    ap.add_argument("--busy", action="store_true", help="keep one core busy with another process meanwhile")
    ap.add_argument("--preview", action="store_true", help="View > Decimated preview while playing")
    ap.add_argument("--every-frame", action="store_true", help="View > Play every frame")
    ap.add_argument("--hide-panels", action="store_true",
                    help="hide the FAP / high-level / muscle docks (the timeline stays): what the panels cost")
    args = ap.parse_args()
    path = args.file or default_stream()

    import os

    os.environ.setdefault("FBA_STUDIO_RECOVERY_DIR", tempfile.mkdtemp())
    from PySide6.QtCore import QSettings, QTimer

    from editor.scene import load_scene
    from editor.window import MainWindow, application

    app = application()
    settings = QSettings(str(Path(tempfile.mkdtemp()) / "bench.ini"), QSettings.Format.IniFormat)
    w = MainWindow(load_scene(args.face) if args.face else None, settings=settings)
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
    if args.preview:
        w.actions["preview"].setChecked(True)
        w.set_preview_while_playing(True)
    tl.every_frame = args.every_frame
    busy = None
    if args.busy:
        import subprocess
        import sys

        busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    if args.hide_panels:
        for name, dock in w.docks.items():
            if name != "Timeline":
                dock.hide()
    rw = w.viewport.plotter.render_window
    times: list[float] = []
    cpu: list[float] = []
    original_refresh = w.refresh

    def timed_refresh() -> None:
        t0, c0 = time.perf_counter(), time.process_time()
        original_refresh()
        rw.WaitForCompletion()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)

    w.pose.changed.disconnect(w.refresh)
    w.pose.changed.connect(timed_refresh)
    app.processEvents()
    tl.loop_box.setChecked(True)
    tl.set_playing(True)
    QTimer.singleShot(int(args.seconds * 1000), app.quit)
    cpu0 = time.process_time()
    app.exec()
    cpu_all = time.process_time() - cpu0
    clock = tl.clock
    achieved = clock.achieved_fps()
    load = os.getloadavg()
    tl.set_playing(False)
    if busy is not None:
        busy.kill()
        busy.wait()
    ms = np.array(times[1:]) * 1000 if len(times) > 1 else np.zeros(1)
    face = w.face
    print(f"stream: {path.name}, {seq_ctl.doc.length} frames at {seq_ctl.doc.fps:g} fps")
    view = w.viewport.widget
    print(f"face: {args.face or 'built-in'}, {len(face.points)} vertices, {len(face.triangles)} triangles; "
          f"window {w.width()}x{w.height()}, view {view.width()}x{view.height()} "
          f"({'native' if getattr(view, 'native', False) else 'QOpenGLWidget'}); "
          f"preview {'on' if w.viewport.previewing or args.preview else 'off'}, "
          f"{'every frame' if args.every_frame else 'real time'}")
    print(f"load average {load[0]:.2f} {load[1]:.2f} on {os.cpu_count()} cores"
          f"{' with one core kept busy by another process' if args.busy else ''}")
    print(f"played {args.seconds:g} s: {clock.shown} frames shown, {clock.dropped} dropped")
    print(f"achieved: {achieved:.1f} fps (target {seq_ctl.doc.fps:g})")
    print(f"refresh per shown frame (resolve, deform, panels, render): median {np.median(ms):.1f} ms, "
          f"p95 {np.percentile(ms, 95):.1f} ms")
    if clock.shown:
        per = args.seconds * 1000 / clock.shown
        print(f"wall time per shown frame: {per:.1f} ms (the rest is Qt painting the window and the X server)")
        print(f"editor CPU per shown frame (all threads): {cpu_all * 1000 / clock.shown:.1f} ms, of which the "
              f"refresh {np.median(cpu[1:] if len(cpu) > 1 else cpu) * 1000:.1f} ms (median)")
    w.close()


if __name__ == "__main__":
    main()
