"""The photo-face file: versioned JSON, validated on load with errors that name the file and the field."""

from __future__ import annotations

import json
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest

from muscles.photo.face import PhotoFaceError, from_json, load_photo_face
from tests.test_photo import DEMO, noise_image

DOC = json.loads(DEMO.read_text())


def write(tmp_path: Path, doc: dict, name: str = "face.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def with_(**changes) -> dict:
    d = json.loads(json.dumps(DOC))
    d.update(changes)
    return d


@pytest.mark.parametrize(
    "doc, message",
    [
        (with_(format="something"), "format"),
        (with_(version=2), "unsupported version 2 (this program reads version 1)"),
        (with_(image=""), "image"),
        (with_(image_size=[512]), "image_size"),
        (with_(view=[10, 10, 5, 50]), "view"),
        (with_(points={**DOC["points"], "6.1": [1, 2]}), "points.6.1: '6.1' is hidden"),
        (with_(points={**DOC["points"], "12.1": [1, 2]}), "points.12.1"),
        (with_(points={**DOC["points"], "3.5": [1, "x"]}), "points.3.5: expected [x, y]"),
        (with_(points={k: v for k, v in DOC["points"].items() if k != "9.15"}), "missing 9.15"),
        (with_(points={**DOC["points"], "3.5": DOC["points"]["3.6"]}), "FAPU"),
        (with_(rig={"open_jawx": {"R": 3}}), "rig.open_jawx"),
        (with_(rig={"open_jaw": {"R": -3}}), "rig.open_jaw.R: expected a positive number"),
        (with_(poses={"joy": {"viseme": 3}}), "poses.joy.viseme"),
        (with_(poses={"joy": {"open_jaw": 1.5}}), "poses.joy.open_jaw: expected an integer"),
    ],
)
def test_bad_documents_name_the_field(tmp_path, doc, message):
    p = write(tmp_path, doc)
    with pytest.raises(PhotoFaceError) as e:
        load_photo_face(p)
    assert str(p) in str(e.value) and message in str(e.value)


def test_broken_json_names_the_line(tmp_path):
    p = tmp_path / "broken.json"
    p.write_text('{\n "format": "fba-photo-face",\n "version": 1,\n oops\n}')
    with pytest.raises(PhotoFaceError, match=r"broken.json:4:\d+: not valid JSON"):
        load_photo_face(p)


def test_image_path_is_relative_to_the_file_and_size_is_checked(tmp_path):
    iio.imwrite(tmp_path / "me.png", noise_image(512, 512))
    p = write(tmp_path, with_(image="me.png"))
    face = load_photo_face(p)
    assert face.image().shape == (512, 512, 3)
    iio.imwrite(tmp_path / "small.png", noise_image(256, 256))
    p2 = write(tmp_path, with_(image="small.png"), "small.json")
    with pytest.raises(PhotoFaceError, match="image_size: the file says 512x512 but small.png is 256x256"):
        load_photo_face(p2).image()
    p3 = write(tmp_path, with_(image="nowhere.png"), "nowhere.json")
    with pytest.raises(PhotoFaceError, match="nowhere.png does not exist"):
        load_photo_face(p3).image()


def test_save_round_trip_keeps_everything(tmp_path):
    iio.imwrite(tmp_path / "me.png", noise_image())
    face = load_photo_face(write(tmp_path, with_(image="me.png", rig={"raise_l_i_eyebrow": {"R": 12.5}})))
    sub = tmp_path / "elsewhere"
    sub.mkdir()
    face.save(sub / "copy.json")
    data = json.loads((sub / "copy.json").read_text())
    assert data["image"] == "../me.png" and data["version"] == 1
    again = load_photo_face(sub / "copy.json")
    assert again.points == face.points and again.rig == face.rig and again.poses == face.poses
    assert again.view == face.view and np.array_equal(again.image(), face.image())


def test_fapu_in_pixels_from_the_points():
    face = from_json(DOC)
    f = face.fapu()
    pts = DOC["points"]
    assert f.ES * 1024 == pytest.approx(pts["3.5"][0] - pts["3.6"][0])
    assert f.MNS * 1024 == pytest.approx(pts["2.2"][1] - pts["9.15"][1])  # image y grows downwards
    assert f.IRISD * 1024 == pytest.approx(pts["3.3"][1] - pts["3.1"][1])


def test_demo_image_needs_scikit_image_or_says_how_to_get_it(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_skimage(name, *args, **kwargs):
        if name.startswith("skimage"):
            raise ImportError("no skimage here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_skimage)
    with pytest.raises(PhotoFaceError, match=r"pip install fba-studio\[photo\]"):
        from_json(DOC).image()


@pytest.mark.filterwarnings("ignore::DeprecationWarning")  # imageio tries its legacy plugins on the bad file
def test_images_of_other_depths_and_channels_become_rgb8(tmp_path):
    from muscles.photo.face import as_rgb8, load_image

    grey16 = (np.arange(64, dtype=np.uint16).reshape(8, 8) * 1000).astype(np.uint16)
    out = as_rgb8(grey16)
    assert out.shape == (8, 8, 3) and out.dtype == np.uint8
    assert out[0, 0, 0] == 0 and out[-1, -1, 0] == round(63000 * 255 / 65535)
    rgba = np.zeros((4, 4, 4), dtype=np.float32)
    rgba[..., 0] = 1.0
    assert np.all(as_rgb8(rgba)[..., 0] == 255) and as_rgb8(rgba).shape == (4, 4, 3)
    iio.imwrite(tmp_path / "g.png", grey16)
    assert load_image("g.png", tmp_path / "g.png").shape == (8, 8, 3)
    (tmp_path / "bad.png").write_bytes(b"not a png")
    with pytest.raises(PhotoFaceError, match="cannot read"):
        load_image("bad.png", tmp_path / "bad.png")
