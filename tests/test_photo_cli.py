"""`fba render --photo` through the project's real command line, the captioned figure, and its errors."""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from codec.faps import fap
from muscles.cli.main import main as fba
from muscles.cli.photo import describe_pose, parse_size
from muscles.photo.face import PhotoFaceError
from tests.test_photo import DEMO

pytestmark = pytest.mark.gui


def needs_demo_image() -> None:
    pytest.importorskip("skimage", reason="the demo portrait ships inside scikit-image (the photo extra)")


@pytest.mark.parametrize("pose", ["joy", "sadness"])
def test_fba_render_photo_pose(tmp_path: Path, pose, capsys):
    needs_demo_image()
    out = tmp_path / f"{pose}.png"
    assert fba(["render", "--photo", str(DEMO), "--pose", pose, str(out), "--size", "256x256"]) == 0
    img = iio.imread(out)
    assert img.shape == (256, 256, 3)
    assert f"wrote {out}" in capsys.readouterr().out


def test_fba_render_photo_figure_has_one_captioned_tile_per_pose(tmp_path: Path):
    needs_demo_image()
    out = tmp_path / "fig3.png"
    assert fba(["render", "--photo", str(DEMO), "--pose", "neutral,joy,sadness", str(out), "--size", "200x200"]) == 0
    img = iio.imread(out)
    assert img.shape[1] == 3 * 200 + 2 * 8  # three tiles and two gaps
    assert img.shape[0] > 200  # plus the caption strip
    tiles = [img[:200, i * 208 : i * 208 + 200] for i in range(3)]
    assert not np.array_equal(tiles[0], tiles[1]) and not np.array_equal(tiles[1], tiles[2])
    strip = img[200:, :200]
    assert strip.min() < 100 and strip.max() == 255  # dark caption text on white


def test_fba_render_photo_refuses_a_video_target(tmp_path: Path, capsys):
    needs_demo_image()
    code = fba(["render", "--photo", str(DEMO), "--pose", "joy", str(tmp_path / "x.mp4")])
    assert code != 0
    assert "x.mp4" in capsys.readouterr().err


def test_unknown_pose_is_a_clear_error(tmp_path: Path, capsys):
    needs_demo_image()
    code = fba(["render", "--photo", str(DEMO), "--pose", "smirk", str(tmp_path / "x.png")])
    assert code != 0
    assert "smirk" in capsys.readouterr().err


def test_describe_pose_reads_the_fap_values():
    v = np.zeros(68, dtype=np.int64)
    assert describe_pose("neutral", v) == "neutral: the photograph as it is"
    v[fap("raise_l_cornerlip").number - 1] = -200
    v[fap("raise_r_i_eyebrow").number - 1] = 100
    assert describe_pose("sad", v) == "sad: mouth corners down, inner brows raised"


def test_parse_size():
    assert parse_size("320x200") == (320, 200) and parse_size(64) == (64, 64) and parse_size(None) is None
    for bad in ("big", "0x10", "10x99999"):
        with pytest.raises(PhotoFaceError, match="--size"):
            parse_size(bad)


def test_fba_render_photo_sequence_to_png_frames(tmp_path: Path):
    needs_demo_image()
    src = Path(__file__).resolve().parents[1] / "assets" / "samples" / "talking.fap"
    out = tmp_path / "frames"
    assert fba(["render", "--photo", str(DEMO), str(src), str(out), "--size", "96x96"]) == 0
    frames = sorted(out.glob("*.png"))
    from codec.fapfile import read_fap

    seq = read_fap(src)
    assert len(frames) == len(seq)
    k = int(np.argmax(seq.values[:, 2]))
    assert iio.imread(frames[0]).shape == (96, 96, 3)
    assert np.any(iio.imread(frames[0]) != iio.imread(frames[k]))  # the jaw moved


def test_photo_renderer_fits_the_view_in_any_frame_size():
    needs_demo_image()
    from muscles.photo.render import PhotoRenderer, render_photo
    from muscles.photo.scene import photo_scene

    sc = photo_scene(DEMO)
    with PhotoRenderer(sc.face, (200, 100), msaa=False) as r:
        wide = r.render()
    assert wide.shape == (100, 200, 3)
    still = render_photo(sc, np.zeros(68, dtype=np.int64), size=(100, 100))
    assert still.shape == (100, 100, 3)
    # the square view sits in the middle of the wide frame (more of the picture shows on either side)
    assert np.abs(wide[:, 50:150].astype(int) - still.astype(int)).mean() < 8
