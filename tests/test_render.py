"""Off-screen rendering: stills differ where the face moves, videos and PNG folders are written atomically."""

from __future__ import annotations

import numpy as np
import pytest

from codec.faps import fap
from codec.sequence import FapSequence
from muscles.deform import Deformer
from muscles.faces.synthetic import synthetic_face
from muscles.render import FaceRenderer, RenderError, parse_size, render_pose, render_sequence
from muscles.rig_build import build_rig

SIZE = (128, 160)


@pytest.fixture(scope="module")
def deformer():
    face = synthetic_face()
    return Deformer(face, build_rig(face))


def _seq(n: int) -> FapSequence:
    s = FapSequence.empty(n, fps=10)
    k = fap("open_jaw").index
    s.mask[:, k] = True
    s.values[:, k] = np.linspace(0, 900, n).astype(int)
    return s


def test_render_pose_shows_the_face_and_its_motion(deformer):
    neutral = render_pose(deformer.face, size=SIZE)
    assert neutral.shape == (SIZE[1], SIZE[0], 3) and neutral.dtype == np.uint8
    v = np.zeros(68)
    v[fap("open_jaw").index] = 1000
    with FaceRenderer(deformer.face, SIZE) as r:
        again = r.render()
        opened = r.render(deformer.deform(v))
    assert np.array_equal(neutral, again)  # a fixed camera: the same pose gives the same picture
    diff = np.abs(opened.astype(int) - neutral.astype(int)).sum(axis=2) > 30
    rows = np.nonzero(diff.any(axis=1))[0]
    assert diff.sum() > 20 and rows.min() > SIZE[1] // 2  # only the lower half of the picture changes
    bg = neutral[0, 0]
    assert (np.abs(neutral.astype(int) - bg).sum(axis=2) > 30).mean() > 0.2  # the face fills the frame


def test_render_sequence_to_mp4(tmp_path, deformer):
    out = tmp_path / "clip.mp4"
    seen = []
    assert render_sequence(_seq(5), deformer, out, size=SIZE, progress=lambda i, n: seen.append((i, n)), msaa=False)
    assert seen == [(i, 5) for i in range(1, 6)]
    import imageio.v2 as iio2

    with iio2.get_reader(out) as rd:
        n = sum(1 for _ in rd)
        assert rd.get_meta_data()["fps"] == pytest.approx(10)
    assert n == 5
    assert [p.name for p in tmp_path.iterdir()] == ["clip.mp4"]


def test_render_sequence_to_png_folder_replaces_an_old_one(tmp_path, deformer):
    out = tmp_path / "frames"
    out.mkdir()
    (out / "stale.png").write_bytes(b"x")
    assert render_sequence(_seq(3), deformer, out, size=SIZE, msaa=False)
    assert sorted(p.name for p in out.iterdir()) == ["frame_00000.png", "frame_00001.png", "frame_00002.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]


@pytest.mark.parametrize("name", ["cut.mp4", "cut_frames"])
def test_a_cancelled_render_leaves_nothing(tmp_path, deformer, name):
    calls = {"n": 0}

    def cancel() -> bool:
        calls["n"] += 1
        return calls["n"] > 2

    assert render_sequence(_seq(6), deformer, tmp_path / name, size=SIZE, cancel=cancel, msaa=False) is False
    assert list(tmp_path.iterdir()) == []


def test_sizes_are_checked():
    assert parse_size("640x800") == (640, 800)
    for bad in ("640", "641x800", "8x8", "axb"):
        with pytest.raises(RenderError):
            parse_size(bad)


def test_a_sheet_tile_equals_the_single_render_of_its_pose(deformer):
    """Every frame is shaded with its own normals: a pose rendered after another (a sheet tile, a video
    frame) looks exactly as the same pose rendered alone (pyvista's smooth-shading copy kept the first's)."""
    v = np.zeros(68)
    v[fap("open_jaw").index] = 1000
    v[fap("raise_l_i_eyebrow").index] = 300
    pts = deformer.deform(v)
    alone = render_pose(deformer.face, pts, size=SIZE, msaa=False)
    with FaceRenderer(deformer.face, SIZE, msaa=False) as r:
        r.render()
        tile = r.render(pts)
    assert np.array_equal(tile, alone)
