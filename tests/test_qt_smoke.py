"""The GUI stack works here: a pyvistaqt QtInteractor renders a mesh under the virtual X display."""

import pytest

pytest.importorskip("pyvistaqt")


def test_qtinteractor_renders_a_mesh(qtbot):
    import pyvista as pv
    from pyvistaqt import QtInteractor

    plotter = QtInteractor(off_screen=False)
    qtbot.addWidget(plotter)
    plotter.resize(320, 240)
    plotter.show()
    plotter.set_background("black")
    plotter.add_mesh(pv.Sphere(radius=1.0), color="white", lighting=False)
    plotter.reset_camera()
    plotter.render()
    img = plotter.screenshot(return_img=True)
    plotter.close()
    assert img.shape[0] > 100 and img.shape[1] > 100
    h, w = img.shape[:2]
    centre = img[h // 2, w // 2]
    corner = img[2, 2]
    assert centre.min() > 200, f"the sphere should be white at the centre, got {centre}"
    assert corner.max() < 30, f"the background should be black, got {corner}"
