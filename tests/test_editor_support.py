"""Fixtures and helpers shared by the editor's GUI tests (the default face, a window on it). No tests here."""

import copy

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QPoint, QSettings  # noqa: E402


@pytest.fixture(scope="module")
def default_scene():
    from editor.scene import load_scene

    return load_scene()


@pytest.fixture
def window(qtbot, tmp_path, default_scene):
    from editor.scene import Scene
    from editor.window import MainWindow

    scene = Scene(default_scene.face, copy.deepcopy(default_scene.rig), library=default_scene.library)
    scene.rebuild_deformer()
    w = MainWindow(scene, settings=QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    w.prompt_unsaved = False
    qtbot.addWidget(w)
    w.resize(1280, 800)
    w.show()
    qtbot.waitExposed(w)
    return w


def mesh_points(w) -> np.ndarray:
    return np.array(w.viewport.mesh.points)


def fp_vertex(w, fp_id: str) -> int:
    return w.face.feature_points[fp_id]


def _display(window, p):
    ren = window.viewport.plotter.renderer
    ren.SetWorldPoint(*p, 1.0)
    ren.WorldToDisplay()
    x, y, _ = ren.GetDisplayPoint()
    h = window.viewport.plotter.height()
    return QPoint(int(round(x)), int(round(h - y)))
