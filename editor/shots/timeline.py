"""Screenshots for docs/sequences.md: the timeline with curves, and the stream info panel.

    xvfb-run -a -s "-screen 0 1920x1080x24" python -m editor.shots.timeline [--out docs/img]

Builds a short keyed animation through the real widgets (record key, smooth interpolation on one key,
a shifted selection), shows three FAP curves, then saves the animation as a bitstream and shows the
stream info panel of the Xface fixture joy.fap (or of the keyed animation when the fixture is absent).
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "img")
    args = ap.parse_args(argv)
    os.environ.setdefault("FBA_STUDIO_RECOVERY_DIR", tempfile.mkdtemp())
    from PySide6.QtCore import QSettings

    from codec.fapfile import read_fap
    from editor.sequence.stream_model import EncodeOptions, encode_preview, summarize
    from editor.shots.window import grab_window
    from editor.window import MainWindow, application

    app = application()
    w = MainWindow(settings=QSettings(str(Path(tempfile.mkdtemp()) / "s.ini"), QSettings.Format.IniFormat))
    w.prompt_unsaved = False
    w.resize(1600, 1000)
    w.show()
    app.processEvents()
    ctl = w.sequence
    tl = ctl.timeline
    ctl.doc.track.length = 50
    ctl.doc.touch()
    poses = {
        0: {},
        12: {"fap:3": 500, "fap:12": 120, "fap:13": 120, "fap:31": 150},
        25: {"fap:3": 150, "fap:12": 200, "fap:13": 200, "fap:31": 40},
        38: {"fap:3": 700, "fap:12": -80, "fap:13": -80, "fap:31": 200},
        49: {},
    }
    for frame, edits in poses.items():
        tl.frame_spin.setValue(frame)
        w.reset_pose()
        for key, value in edits.items():
            w.edit(key, value)
        tl.record_key()
    ctl.doc.select_keys([12, 25])
    tl.set_interp("smooth")
    ctl.doc.select_faps([3, 12, 31])
    ctl.doc.select_keys([25])
    tl.frame_spin.setValue(19)
    ctl.timeline_dock.setMinimumHeight(420)
    app.processEvents()
    args.out.mkdir(parents=True, exist_ok=True)
    shot = args.out / "timeline.png"
    ctl.timeline_dock.grab().save(str(shot))
    print(f"wrote {shot}")

    fixture = ROOT.parent / "shared" / "fixtures" / "xface-fap" / "joy.fap"
    seq = read_fap(fixture) if fixture.exists() else ctl.doc.sequence()
    data = encode_preview(seq, EncodeOptions(quant=2, intra_period=25)).data
    ctl.stream_panel.show_summary(summarize(data), f"{fixture.stem if fixture.exists() else 'keyed'}.fba "
                                  "(predictive, fap_quant 2, I-plane every 25 frames)")
    ctl.stream_dock.setFloating(True)
    ctl.stream_dock.resize(560, 640)
    ctl.stream_dock.show()
    app.processEvents()
    shot = args.out / "stream_info.png"
    ctl.stream_dock.grab().save(str(shot))
    print(f"wrote {shot}")
    full = args.out / "timeline_window.png"
    ctl.stream_dock.setFloating(False)
    app.processEvents()
    grab_window(w).save(str(full))
    print(f"wrote {full}")
    w.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
