"""Rendered photo faces (pyvista off screen, under the virtual display): texture content follows the FAPs,
the picture's border stays put, an opened jaw shows a dark mouth, and `fba render --photo` works headless."""

from __future__ import annotations

import argparse
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from codec.faps import fap
from muscles.cli.photo import render_cli
from muscles.photo.face import load_photo_face
from muscles.photo.render import CAVITY_DEEP, render_photo
from muscles.photo.scene import PhotoDeformer, PhotoScene, photo_face_mesh, photo_rig
from tests.test_photo import DEMO, noise_image

pytestmark = pytest.mark.gui


@pytest.fixture(scope="module")
def scene() -> PhotoScene:
    photo = load_photo_face(DEMO)
    photo.set_image(noise_image())
    photo.view = None  # the whole picture, one output pixel per image pixel
    fm = photo_face_mesh(photo)
    rig = photo_rig(fm)
    return PhotoScene(photo, fm, rig, PhotoDeformer(fm, rig))


@pytest.fixture(scope="module")
def neutral(scene) -> np.ndarray:
    return render_photo(scene, np.zeros(68, dtype=np.int64), size=(512, 512))


def pose(**values: int) -> np.ndarray:
    v = np.zeros(68, dtype=np.int64)
    for k, x in values.items():
        v[fap(k).number - 1] = x
    return v


def best_shift(before: np.ndarray, after: np.ndarray, xy: tuple[float, float], r: int = 4, search: int = 12):
    """Where the patch of ``before`` around xy went in ``after`` (integer pixel shift with the least error)."""
    x, y = int(round(xy[0])), int(round(xy[1]))
    patch = before[y - r : y + r + 1, x - r : x + r + 1].astype(np.float64)
    best, where = np.inf, (0, 0)
    for dy in range(-search, search + 1):
        for dx in range(-search, search + 1):
            cand = after[y + dy - r : y + dy + r + 1, x + dx - r : x + dx + r + 1].astype(np.float64)
            err = np.mean((cand - patch) ** 2)
            if err < best:
                best, where = err, (dx, dy)
    return np.array(where)


def test_neutral_render_reproduces_the_photo(scene, neutral):
    diff = np.abs(neutral.astype(int) - scene.photo.image().astype(int))
    assert neutral.shape == (512, 512, 3)
    assert diff.mean() < 2.0 and np.percentile(diff, 99) < 12


@pytest.mark.parametrize(
    "name, value",
    [("raise_l_i_eyebrow", 200), ("raise_r_cornerlip_o", 500), ("open_jaw", 700), ("stretch_l_cornerlip_o", 120),
     ("raise_nose", 200)],
)  # fmt: skip
def test_fap_moves_its_feature_points_texture_by_value_times_fapu(scene, neutral, name, value):
    f = fap(name)
    img = render_photo(scene, pose(**{name: value}), size=(512, 512))
    assert not scene.deformer.last_clamp.clamped
    expected = value * scene.rig.fapu[f.unit] * np.array([f.direction[0], -f.direction[1]])  # pixels, y down
    assert np.abs(expected).max() >= 3.0
    shift = best_shift(neutral, img, scene.photo.points[f.feature_point], r=3)
    assert np.all(np.abs(shift - expected) <= 1.0), f"{name}: content moved {shift}, expected {expected}"


def test_image_border_never_moves_in_the_picture(scene, neutral):
    strong = pose(open_jaw=1000, raise_l_i_eyebrow=300, raise_r_i_eyebrow=300, raise_l_cornerlip=900,
                  stretch_r_cornerlip=250, puff_l_cheek=200, bend_nose=300, squeeze_l_eyebrow=200)  # fmt: skip
    img = render_photo(scene, strong, size=(512, 512))
    ring = np.zeros(img.shape[:2], dtype=bool)
    ring[:3], ring[-3:], ring[:, :3], ring[:, -3:] = True, True, True, True
    assert np.array_equal(img[ring], neutral[ring])
    changed = np.any(img != neutral, axis=2)
    assert changed.any()
    ys, xs = np.nonzero(changed)
    # everything that changed lies around the face, far from the border
    assert xs.min() > 100 and xs.max() < 350 and ys.min() > 40 and ys.max() < 260


def test_open_jaw_shows_a_dark_mouth_interior(scene, neutral):
    img = render_photo(scene, pose(open_jaw=900), size=(512, 512))
    x = int(round(scene.photo.points["2.3"][0]))
    column = img[140:165, x].astype(int)
    dark = np.all(np.abs(column - np.array(CAVITY_DEEP)) < 40, axis=1)
    assert dark.sum() >= 3, "no dark interior between the lips"
    assert not np.any(np.all(np.abs(neutral[140:165, x].astype(int) - np.array(CAVITY_DEEP)) < 40, axis=1))


@pytest.mark.parametrize("pose_name", ["joy", "sadness"])
def test_fba_render_photo_writes_the_pose_headless(tmp_path: Path, pose_name, capsys):
    pytest.importorskip("skimage", reason="the demo portrait ships inside scikit-image (the photo extra)")
    out = tmp_path / f"{pose_name}.png"
    args = argparse.Namespace(photo=str(DEMO), pose=pose_name, output=str(out), size=300)
    assert render_cli(args) == 0
    img = iio.imread(out)
    assert img.shape[:2] == (300, 300)
    neutral_out = tmp_path / "neutral.png"
    render_cli(argparse.Namespace(photo=str(DEMO), pose="neutral", output=str(neutral_out), size=300))
    base = iio.imread(neutral_out)
    diff = np.any(img != base, axis=2)
    assert diff[100:220, 80:220].sum() > 200  # the face changed ...
    assert not diff[:20].any() and not diff[:, :15].any()  # ... the background at the edges did not
    assert f"pose {pose_name}" in capsys.readouterr().out
