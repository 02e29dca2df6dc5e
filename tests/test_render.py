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


def _frames(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("frame_"))


def test_render_sequence_to_a_new_png_folder(tmp_path, deformer):
    out = tmp_path / "frames"
    assert render_sequence(_seq(3), deformer, out, size=SIZE, msaa=False)
    assert _frames(out) == ["frame_00000.png", "frame_00001.png", "frame_00002.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]


def test_a_folder_with_the_users_files_is_refused_before_rendering(tmp_path, deformer):
    out = tmp_path / "frames"
    (out / "sub").mkdir(parents=True)
    (out / "notes.txt").write_text("mine")
    (out / "sub" / "keep.png").write_bytes(b"x")
    calls = []
    with pytest.raises(RenderError, match="not empty.*--overwrite"):
        render_sequence(_seq(3), deformer, out, size=SIZE, msaa=False, progress=lambda i, n: calls.append(i))
    assert calls == []  # refused before the first frame
    assert (out / "notes.txt").read_text() == "mine" and (out / "sub" / "keep.png").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]


def test_overwrite_replaces_only_the_renderers_own_frames(tmp_path, deformer):
    out = tmp_path / "frames"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "sub").mkdir()
    for i in range(5):  # an earlier, longer render
        (out / f"frame_{i:05d}.png").write_bytes(b"old")
    assert render_sequence(_seq(3), deformer, out, size=SIZE, msaa=False, overwrite=True)
    assert _frames(out) == ["frame_00000.png", "frame_00001.png", "frame_00002.png"]
    assert all((out / n).read_bytes()[:4] == b"\x89PNG" for n in _frames(out))
    assert (out / "notes.txt").read_text() == "mine" and (out / "sub").is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["frames"]


@pytest.mark.parametrize("name", ["clip.avi", "clip.png", "x.gif"])
def test_an_unknown_output_type_lists_the_supported_ones(tmp_path, deformer, name):
    with pytest.raises(RenderError, match=r"unknown output type .*\.mp4.*folder of PNG frames"):
        render_sequence(_seq(2), deformer, tmp_path / name, size=SIZE, msaa=False)
    assert list(tmp_path.iterdir()) == []


def test_outputs_get_the_users_normal_modes(tmp_path, deformer):
    import os
    import stat

    old = os.umask(0o022)
    try:
        assert render_sequence(_seq(2), deformer, tmp_path / "v.mp4", size=SIZE, msaa=False)
        assert render_sequence(_seq(2), deformer, tmp_path / "f", size=SIZE, msaa=False)
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "v.mp4").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "f").stat().st_mode) == 0o755
    assert stat.S_IMODE((tmp_path / "f" / "frame_00000.png").stat().st_mode) == 0o644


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
