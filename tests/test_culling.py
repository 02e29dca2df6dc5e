"""Back-face culling in the viewport (editor.view.culling): exact where it is used, off where it would not be."""

from __future__ import annotations

import numpy as np
import pytest

from editor.view.culling import draw_plan

CUBE = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=float)
#: the cube's 12 triangles, counter-clockwise seen from outside
CUBE_TRI = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                     [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])  # fmt: skip


CHIN = np.array([0.5, -1.0, 0.5])  # below the cube: nothing of it is open above the chin


def test_a_closed_mesh_wound_outwards_is_culled_and_drawn_once():
    plan = draw_plan(CUBE_TRI, CUBE, CHIN)
    assert plan.cull and np.array_equal(plan.triangles, CUBE_TRI)
    assert not draw_plan(CUBE_TRI, CUBE).cull, "without a chin there is no telling where the face opens"


def test_inward_or_inconsistent_winding_is_drawn_as_it_is_without_culling():
    inward = draw_plan(CUBE_TRI[:, ::-1], CUBE, CHIN)
    assert not inward.cull and np.array_equal(inward.triangles, CUBE_TRI[:, ::-1])
    mixed = CUBE_TRI.copy()
    mixed[3] = mixed[3, ::-1]
    assert not draw_plan(mixed, CUBE, CHIN).cull


def test_a_skin_open_above_the_chin_is_not_culled_one_open_below_it_is():
    top_open = CUBE_TRI[[i for i, t in enumerate(CUBE_TRI) if not (CUBE[t, 1] == 1).all()]]  # no y = 1 side
    assert not draw_plan(top_open, CUBE, CHIN).cull  # one could look in from above, at the back faces
    assert draw_plan(top_open, CUBE, np.array([0.5, 1.5, 0.5])).cull  # open only below the "chin"


def test_an_open_card_beside_a_closed_part_is_drawn_from_both_sides():
    card_pts = np.array([[3, 0, 0], [4, 0, 0], [3, 1, 0], [4, 1, 0]], dtype=float)
    card = np.array([[8, 9, 11], [8, 11, 10]])
    plan = draw_plan(np.vstack([CUBE_TRI, card]), np.vstack([CUBE, card_pts]), CHIN)
    assert plan.cull and len(plan.triangles) == 12 + 2 + 2
    assert {tuple(t) for t in plan.triangles[12:]} == {tuple(t) for t in card} | {tuple(t[::-1]) for t in card}


def test_the_built_in_head_is_closed_behind_its_lips_and_lids_and_culled():
    """The generator closes the skin behind the lips (the mouth's interior) and the lids (the eye sockets):
    before, the lips' and lids' sleeves ended in free edges and the skull's inside showed at the corners."""
    from muscles.faces.mesh import load_face

    face = load_face()
    tri, pts = face.triangles, face.points
    n = face.n_vertices
    directed = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    code = directed[:, 0] * n + directed[:, 1]
    open_edges = directed[~np.isin(code, directed[:, 1] * n + directed[:, 0])]
    assert not (pts[open_edges.ravel(), 1] >= face.fp_position("2.1")[1]).any(), "the face is open above the chin"
    assert draw_plan(tri, pts, face.fp_position("2.1")).cull


pytest.importorskip("pyvistaqt")

from tests import test_editor_support as support  # noqa: E402
from tests.test_ict import KIT_DIR, OBJ  # noqa: E402

default_scene, window = support.default_scene, support.window


def _views(w):
    """Front, profile, three-quarter from below and above, from behind above (the lashes' far side)."""
    cam = w.viewport.plotter.camera
    for azimuth, elevation in ((0, 0), (90, 0), (35, -25), (-30, 15), (160, 40)):
        w.viewport.front_view()
        cam.Azimuth(azimuth)
        cam.Elevation(elevation)
        cam.OrthogonalizeViewUp()
        w.viewport.plotter.renderer.ResetCameraClippingRange()
        yield (azimuth, elevation)


#: the library's widest mouths (visemes aa and oh, surprise at full intensity), a pucker, closed eyes with the
#: head turned and the jaw open (edit key: value)
POSES = {"aa": {"viseme:select1": 10}, "oh": {"viseme:select1": 13}, "surprise": {"expression:select1": 6},
         "pucker": {"fap:16": 400, "fap:17": 400, "fap:6": -200, "fap:7": -200},
         "closed eyes, head turned": {"fap:19": 1100, "fap:20": 1100, "fap:21": 1100, "fap:22": 1100,
                                      "fap:49": 30000, "fap:3": 600}}  # fmt: skip


def _culling_changes_no_pixel(window, poses: dict) -> None:
    """Each pose from each of `_views`: the render with back faces culled is the render without (to 20 pixels
    of anti-aliasing noise)."""
    prop = window.viewport.actor.GetProperty()
    for name, pose in poses.items():
        window.reset_pose()
        for key, value in pose.items():
            window.edit(key, value)
        for view in _views(window):
            culled = window.viewport.render_still(multi_samples=0).astype(int)
            prop.BackfaceCullingOff()
            whole = window.viewport.render_still(multi_samples=0).astype(int)
            prop.BackfaceCullingOn()
            differ = int((np.abs(culled - whole).max(axis=2) > 8).sum())
            assert differ <= 20, f"{name}, view {view}: {differ} pixels differ with back faces culled"


@pytest.mark.gui
def test_culling_the_built_in_head_changes_no_pixel_from_any_side(window):
    assert window.viewport.actor.GetProperty().GetBackfaceCulling(), "the built-in head is closed: culled"
    assert len(window.viewport.mesh.regular_faces) == len(window.face.triangles)  # no card drawn twice
    # its pucker within the corners' fold-free range (-45): at -200 the skin beside the corners folds over
    # (118 flipped triangles, `fba face check`'s measure), and a fold shows its back faces whether culled or not
    pucker = {**POSES["pucker"], "fap:6": -45, "fap:7": -45}
    _culling_changes_no_pixel(window, {**POSES, "pucker": pucker, "open_jaw 600": {"fap:3": 600}})


@pytest.mark.gui
@pytest.mark.skipif(not OBJ.is_file(), reason=f"ICT-FaceKit fixtures not found at {KIT_DIR}")
def test_culling_the_ict_head_changes_no_pixel_from_any_side(window, monkeypatch):
    monkeypatch.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
    assert window.open_face("ict-facekit")
    lashes = np.concatenate([ids for g, ids in window.face.groups.items() if g.startswith("lashes")])
    drawn = window.viewport.mesh.regular_faces
    assert len(drawn) == len(window.face.triangles) + np.isin(window.face.triangles, lashes).all(axis=1).sum()
    assert window.viewport.actor.GetProperty().GetBackfaceCulling(), "the kit's head is closed and wound outwards"
    _culling_changes_no_pixel(window, POSES)
