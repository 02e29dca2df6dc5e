"""A photo face in the main window: menu actions, opening, sliders, overlays, heat map, timeline and export."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codec.faps import fap
from editor.photo import hooks as photo_hooks
from muscles.photo.scene import PhotoDeformer
from tests.test_photo import DEMO

pytestmark = pytest.mark.gui
pytest.importorskip("skimage", reason="the demo portrait ships inside scikit-image (the photo extra)")
SAMPLE = Path(__file__).resolve().parents[1] / "assets" / "samples" / "talking.fap"  # open_jaw keys


@pytest.fixture
def window(qtbot):
    from editor.window import MainWindow

    w = MainWindow()
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    yield w
    w.undo_stack.setClean()  # nothing to ask about when the test closes it


@pytest.fixture
def photo_window(window):
    assert window.open_file(DEMO)  # through the .json opener the hooks registered
    return window


def test_install_adds_file_actions_before_quit(window):
    texts = [a.text() for a in window.menus["File"].actions()]
    assert "Open p&hoto face…" in texts and "Place points on a photo…" in texts and "Save photo face as…" in texts
    assert texts.index("Place points on a photo…") < texts.index("&Quit")
    assert ".json" in window.file_openers


def test_open_photo_face_shows_the_textured_photo(photo_window):
    w = photo_window
    assert w.face.name == "photo:astronaut"
    assert isinstance(w.scene.deformer, PhotoDeformer)
    assert w.viewport.actor.GetTexture() is not None
    assert w.viewport.mesh.active_texture_coordinates.shape == (w.face.n_vertices, 2)
    img = w.viewport.render_still(multi_samples=0)
    h, wd = img.shape[:2]
    centre = img[h // 3 : 2 * h // 3, wd // 3 : 2 * wd // 3].reshape(-1, 3).astype(float)
    # skin tones of the portrait, not the flat vertex-colour shading of a mesh: red above blue, varied
    assert centre[:, 0].mean() > centre[:, 2].mean() + 20 and centre.std(axis=0).mean() > 10
    assert "pixels per unit" in w.fapu_label.text()
    # the face's own colours (used by export and other renderers) are the photo's, not the texture's white
    assert w.face.colors[: w.face.photo_mesh.n_points].mean() < 200


def test_sliders_move_the_photo_and_undo_restores(photo_window):
    w = photo_window
    vid = w.face.feature_points["8.3"]
    before = w.viewport.points[vid].copy()
    w.edit("fap:59", 400)  # raise_l_cornerlip_o
    moved = w.viewport.points[vid] - before
    np.testing.assert_allclose(moved[:2], [0.0, 400 * w.scene.rig.fapu.MNS], atol=1e-3)
    w.undo_stack.undo()
    np.testing.assert_allclose(w.viewport.points[vid], before, atol=1e-9)


def test_overlays_and_heat_map_work_on_the_photo(photo_window):
    w = photo_window
    for kind in ("feature_points", "regions", "ellipses"):
        w.set_overlay(kind, True)
    w.set_overlay("heat_map", True)
    w.set_heat_source("fap", fap("raise_l_i_eyebrow").number)
    weights = w.heat_weights()
    assert weights is not None and weights[w.face.feature_points["4.1"]] == pytest.approx(1.0, abs=0.05)
    w.refresh()


def test_timeline_plays_a_sequence_on_the_photo_and_export_renders_it(photo_window, tmp_path):
    w = photo_window
    assert w.sequence.open_sequence(SAMPLE)
    doc = w.sequence.doc
    seq = doc.sequence()
    k = int(np.argmax(seq.values[:, 2]))  # the widest open jaw
    assert seq.values[k, 2] > 0
    doc.set_playhead(k)
    pk = w.viewport.points.copy()
    chin = w.face.feature_points["2.1"]
    assert doc.frame(k)[0][2] > 0  # the timeline sent the frame to the pose ...
    shown = w.resolved[2]  # ... and the window resolved it (visemes add their own open_jaw)
    np.testing.assert_allclose(pk[chin, 1] - w.face.points[chin, 1], -shown * w.scene.rig.fapu.MNS, atol=1e-3)
    doc.set_playhead(0)
    np.testing.assert_allclose(w.viewport.points[chin, 1] - w.face.points[chin, 1],
                               -w.resolved[2] * w.scene.rig.fapu.MNS, atol=1e-3)  # fmt: skip
    from editor.sequence.export import export_sequence

    out = export_sequence(w, seq, tmp_path / "frames", "png", (160, 120))
    files = sorted(out.glob("*.png"))
    assert len(files) == len(seq)
    import imageio.v3 as iio

    first, widest = iio.imread(files[0]), iio.imread(files[k])
    assert first.shape[:2] == (120, 160)
    assert np.any(first != widest), "the exported frames do not follow the sequence"
    # the export draws the photo's texture (as the stills do), not the wireframe's vertex colours
    from muscles.photo.render import PhotoRenderer

    with PhotoRenderer(w.face, (160, 120)) as r:
        still = r.render(w.viewport.points)  # the playhead is at frame 0
    diff = np.abs(first[..., :3].astype(float) - still[..., :3].astype(float)).mean()
    assert diff < 12, f"the exported frame does not look like the textured photo (mean difference {diff:.1f})"


def test_place_points_then_use_in_editor(window, qtbot, tmp_path):
    import json

    import imageio.v3 as iio

    from muscles.photo.face import ANCHOR_IDS
    from tests.test_photo import noise_image

    iio.imwrite(tmp_path / "p.png", noise_image())
    points = json.loads(DEMO.read_text())["points"]
    window.photo_actions[1].trigger()  # File > Place points on a photo...
    dlg = window.photo_placement
    qtbot.waitExposed(dlg)
    assert not dlg.buttons["use"].isEnabled()
    assert dlg.open_image(tmp_path / "p.png")
    for k in ANCHOR_IDS:
        dlg.model.click(*points[k])
    assert dlg.buttons["use"].isEnabled()
    dlg.buttons["use"].click()
    assert window.face.name == "photo" and isinstance(window.scene.deformer, PhotoDeformer)
    assert window.face.feature_points.keys() >= set(ANCHOR_IDS)


def test_a_saved_project_reopens_on_the_photo(photo_window, qtbot, tmp_path):
    from editor.window import MainWindow

    w = photo_window
    w.edit("fap:31", 120)
    proj = tmp_path / "p.fbaproj"
    assert w.save_project_to(proj)
    other = MainWindow()
    qtbot.addWidget(other)
    assert other.open_file(proj)
    assert other.face.name == "photo:astronaut" and isinstance(other.scene.deformer, PhotoDeformer)
    assert other.pose.state().values[30] == 120
    other.undo_stack.setClean()


def test_tuned_radius_is_saved_as_a_rig_tweak_and_comes_back(photo_window, qtbot, tmp_path):
    from muscles.photo.face import load_photo_face

    w = photo_window
    m = next(m for m in w.scene.rig.muscles if getattr(m, "point", None) == "4.1")
    w.tuning.set(m.name, "radius", m.radius * 1.5)  # what the muscle panel does
    out = tmp_path / "tuned.json"
    assert photo_hooks.save_photo_face(w, out)
    saved = load_photo_face(out)
    assert saved.rig["raise_l_i_eyebrow"]["R"] == pytest.approx(m.radius, rel=1e-3)
    assert w.open_file(out)
    again = next(x for x in w.scene.rig.muscles if x.name == m.name)
    assert again.radius == pytest.approx(m.radius, rel=1e-3)
