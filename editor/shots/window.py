"""Screenshots of the editor for the docs, taken from the real window (run under Xvfb):

    xvfb-run -a -s "-screen 0 1920x1080x24" python -m editor.shots.window docs/img

Writes editor_neutral.png (the default face, nothing selected), editor_joy_overlays.png (expression
joy at intensity 63 with feature points and ellipses) and editor_tuning.png (a brow muscle
selected in the muscle panel, its R enlarged, the R regions and its weights as a heat map). The
3-D view is rendered once per still with 8x multisampling, as stills should be, and pasted into the window grab.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path


def grab_window(w):
    """The window as a QPixmap with the 3-D view's own 8x-multisampled render pasted in: a native GL view
    (editor.view.native) is not in what `QWidget.grab` reads."""
    from PySide6.QtCore import QPoint  # noqa: PLC0415
    from PySide6.QtGui import QImage, QPainter  # noqa: PLC0415

    img = w.viewport.render_still(multi_samples=8)
    pixmap = w.grab()
    view = w.viewport.widget
    h, wd = img.shape[:2]
    still = QImage(img.tobytes(), wd, h, 3 * wd, QImage.Format.Format_RGB888)
    painter = QPainter(pixmap)
    painter.drawImage(view.mapTo(w, QPoint(0, 0)), still.scaled(view.width(), view.height()))
    painter.end()
    return pixmap


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0] if args else "docs/img")
    out.mkdir(parents=True, exist_ok=True)
    from PySide6.QtCore import QSettings, Qt

    from editor.window import MainWindow, application

    app = application()
    w = MainWindow(settings=QSettings(str(Path(tempfile.mkdtemp()) / "shots.ini"), QSettings.Format.IniFormat))
    w.prompt_unsaved = False
    w.resize(1280, 800)
    w.show()

    def shot(name: str) -> None:
        for _ in range(5):
            app.processEvents()
        grab_window(w).save(str(out / name))
        print(out / name)

    shot("editor_neutral.png")

    hl = w.highlevel_panel
    combo = hl.combos["expression:select1"]
    combo.setCurrentIndex(combo.findData(1))
    hl.sliders["expression:intensity1"].setValue(63)
    for kind in ("feature_points", "ellipses"):
        w.set_overlay(kind, True)
    shot("editor_joy_overlays.png")

    for kind in ("feature_points", "ellipses"):
        w.set_overlay(kind, False)
    w.set_overlay("regions", True)
    w.reset_pose()
    w.docks["Muscles"].raise_()
    name = "brow_l_inner"
    w.muscle_panel.list.setCurrentItem(w.muscle_panel.list.findItems(name, Qt.MatchFlag.MatchExactly)[0])
    w.muscle_panel.spins["radius"].setValue(w.rig.muscle(name).radius * 1.5)
    w.fap_panel.set_filter("eyebrow")
    w.fap_panel.rows[31].slider.setValue(500)
    w.set_heat_source("muscle", name)
    w.set_overlay("heat_map", True)
    shot("editor_tuning.png")
    w.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
