"""File > Import a head mesh: a user's mesh and feature points through muscles.faces.importer, shown and rigged."""

import numpy as np
import pytest

pytest.importorskip("pyvistaqt")

from PySide6.QtCore import QSettings  # noqa: E402


@pytest.fixture(scope="module")
def default_scene():
    from editor.scene import load_scene

    return load_scene()


@pytest.fixture
def window(qtbot, tmp_path, default_scene):
    from editor.window import MainWindow

    w = MainWindow(default_scene, settings=QSettings(str(tmp_path / "s.ini"), QSettings.Format.IniFormat))
    w.prompt_unsaved = False
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    return w


def mesh_points(w) -> np.ndarray:
    return np.array(w.viewport.mesh.points)



def test_import_a_head_mesh(window, tmp_path, default_scene):
    """Open a different face: a user's mesh and its feature points go through muscles.faces.importer."""
    import pyvista as pv

    from muscles.faces.featurefile import FeaturePoints, write_feature_points

    face = default_scene.face
    pts = face.points * 0.9
    tri = face.triangles
    mesh = pv.PolyData(pts, np.hstack([np.full((len(tri), 1), 3), tri]).ravel())
    mesh.save(tmp_path / "head.ply")
    write_feature_points(tmp_path / "head.fp.json", FeaturePoints.from_coords(
        {k: pts[v] for k, v in face.feature_points.items()}))
    assert window.import_face(tmp_path / "head.ply", tmp_path / "head.fp.json")
    assert window.viewport.mesh.n_points == len(pts)
    assert np.allclose(mesh_points(window), window.face.points)
    assert (tmp_path / "head.face.npz").is_file() and window.project.face == str(tmp_path / "head.face.npz")
    window.fap_panel.rows[3].slider.setValue(1000)
    chin = window.face.feature_points["2.1"]
    assert mesh_points(window)[chin, 1] == pytest.approx(window.face.points[chin, 1] - 1000 * window.rig.fapu.MNS,
                                                         rel=1e-3)
