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


def sphere_face(resolution: int = 24):
    """A sphere with the few feature points FAPU needs: the window's behaviour without the default head's cost."""
    import pyvista as pv

    from muscles.faces.mesh import FaceMesh

    s = pv.Sphere(radius=80, theta_resolution=resolution, phi_resolution=resolution)
    pts = np.asarray(s.points, float)
    tri = s.faces.reshape(-1, 4)[:, 1:].astype(np.int64)
    col = np.tile(np.array([230, 190, 160], np.uint8), (len(pts), 1))
    targets = {"3.5": (31, 30, 70), "3.6": (-31, 30, 70), "9.15": (0, -10, 78), "2.2": (0, -40, 70),
               "8.3": (27, -42, 65), "8.4": (-27, -42, 65), "3.1": (31, 36, 70), "3.3": (31, 24, 70),
               "2.1": (0, -75, 40)}  # fmt: skip
    fps = {k: int(np.argmin(np.linalg.norm(pts - np.array(v), axis=1))) for k, v in targets.items()}
    return FaceMesh(pts, tri, col, {}, fps, {}, {})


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
