"""Photo faces: a portrait image plus its 2-D feature points, stored as versioned JSON.

Why a file of its own: the image stays where the user keeps it (the file holds its path, relative to
the JSON file when possible), and what a person corrected by hand (points, rig tweaks, poses) is kept
apart from anything derived (the wireframe, the weights), which is rebuilt on load.

Points are in image pixels, x to the right and y down, as a person clicks them. The standard's axes
(+x = the face's own left = the viewer's right for a frontal portrait, +y up) are one sign flip away:
`face_xy()`.

The image ``skimage:astronaut`` names the public-domain NASA portrait of Eileen Collins that ships
inside scikit-image (``skimage.data.astronaut()``); it needs the optional extra ``fba-studio[photo]``.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from codec.atomic import atomic_write
from codec.errors import FbaError
from codec.faps import FAPS, fap, low_level_values
from codec.fapu import Fapu, FapuError
from codec.fdp import FEATURE_POINT_IDS, sort_key
from muscles.versioned import declare, read_json

PHOTO_FACE_FILE = declare("fba-photo-face", 1)
FORMAT, VERSION = PHOTO_FACE_FILE.name, PHOTO_FACE_FILE.version
DEMO_IMAGE = "skimage:astronaut"

#: Feature points that a frontal photograph can show. Hidden ones (tongue 6.x, top of spine 7.1, teeth
#: 9.8-9.11, top and back of the skull 11.4-11.6) have no place on a 2-D picture.
HIDDEN_POINTS = frozenset({"6.1", "6.2", "6.3", "6.4", "7.1", "9.8", "9.9", "9.10", "9.11", "11.4", "11.5", "11.6"})
PHOTO_POINT_IDS: tuple[str, ...] = tuple(p for p in FEATURE_POINT_IDS if p not in HIDDEN_POINTS)

#: The anchors a user clicks first (both pupils, nose tip, both outer mouth corners, chin); the rest is fitted.
ANCHOR_IDS: tuple[str, ...] = ("3.5", "3.6", "9.3", "8.3", "8.4", "2.1")

#: Points the wireframe and the FAPU cannot do without.
REQUIRED_POINTS: tuple[str, ...] = (
    "2.1", "2.2", "2.3", "2.4", "2.5", "3.1", "3.3", "3.5", "3.6", "8.3", "8.4", "9.15",
)  # fmt: skip


class PhotoFaceError(FbaError):
    """A photo-face file that cannot be used; the message names the file and the field."""


@dataclass
class PhotoFace:
    """An image and its feature points (fp id -> (x, y) pixels), with the user's rig tweaks and poses."""

    image_ref: str
    points: dict[str, tuple[float, float]]
    image_size: tuple[int, int] | None = None  # (width, height), checked against the image on load
    view: tuple[float, float, float, float] | None = None  # crop (x0, y0, x1, y1) for renders; None = all
    rig: dict[str, dict[str, float]] = field(default_factory=dict)  # FAP name -> {"R": px, ...}
    poses: dict[str, dict[str, int]] = field(default_factory=dict)  # pose name -> FAP name -> value
    source: Path | None = None  # the JSON file it came from (relative image paths resolve against it)
    _image: np.ndarray | None = field(default=None, repr=False, compare=False)

    # -- the image ----------------------------------------------------------------------------------
    def image_path(self) -> Path | None:
        if self.image_ref.startswith("skimage:"):
            return None
        p = Path(self.image_ref)
        if not p.is_absolute() and self.source is not None:
            p = self.source.parent / p
        return p

    def image(self) -> np.ndarray:
        """The image as (H, W, 3) uint8, loaded once."""
        if self._image is None:
            self._image = load_image(self.image_ref, self.image_path(), where=str(self.source or "photo face"))
            h, w = self._image.shape[:2]
            if self.image_size is not None and tuple(self.image_size) != (w, h):
                raise PhotoFaceError(
                    f"{self.source or 'photo face'}: image_size: the file says {self.image_size[0]}x"
                    f"{self.image_size[1]} but {self.image_ref} is {w}x{h}; the points would not fit it"
                )
            self.image_size = (w, h)
        return self._image

    def set_image(self, image: np.ndarray) -> None:
        """Use an in-memory image (tests, the placement dialog) instead of loading ``image_ref``."""
        self._image = as_rgb8(image)
        self.image_size = (self._image.shape[1], self._image.shape[0])

    # -- geometry -----------------------------------------------------------------------------------
    def face_xy(self, fp: str) -> np.ndarray:
        """A point in the standard's axes (x to the face's left = image right, y up), in pixels."""
        x, y = self.points[fp]
        return np.array([x, -y])

    def fapu(self) -> Fapu:
        """FAPU from the feature points, in pixels per FAP unit."""
        pts = {k: (v[0], -v[1], 0.0) for k, v in self.points.items()}
        try:
            return Fapu.from_feature_points(pts)
        except FapuError as e:
            raise PhotoFaceError(f"{self.source or 'photo face'}: points: {e}") from None

    def pose_vector(self, name: str) -> np.ndarray | None:
        """One of the photo's own poses as a length-68 FAP vector, or None when it has none of that name."""
        if name not in self.poses:
            return None
        v = np.zeros(len(FAPS), dtype=np.int64)
        for key, value in self.poses[name].items():
            v[fap(key).number - 1] = value
        return v

    # -- the file -----------------------------------------------------------------------------------
    def to_json(self, relative_to: Path | None = None) -> dict:
        ref = self.image_ref
        if relative_to is not None and not ref.startswith("skimage:"):
            p = Path(ref) if Path(ref).is_absolute() or self.source is None else self.source.parent / ref
            try:
                ref = os.path.relpath(p.resolve(), relative_to.resolve())
            except ValueError:  # another drive on Windows
                ref = str(p.resolve())
        out: dict = {"format": FORMAT, "version": VERSION, "image": ref}
        if self.image_size is not None:
            out["image_size"] = list(self.image_size)
        if self.view is not None:
            out["view"] = [round(float(v), 2) for v in self.view]
        out["points"] = {
            k: [round(float(x), 2), round(float(y), 2)] for k, (x, y) in sorted(self.points.items(), key=_key)
        }
        if self.rig:
            out["rig"] = self.rig
        if self.poses:
            out["poses"] = self.poses
        return out

    def save(self, path: "str | os.PathLike[str]") -> None:
        """Write the file; a relative image path is rewritten relative to the new file's folder."""
        path = Path(path)
        doc = self.to_json(relative_to=path.parent)
        atomic_write(path, json.dumps(doc, indent=1) + "\n")
        self.image_ref, self.source = doc["image"], path  # the face now lives there


def _key(item: tuple[str, object]) -> tuple[int, int]:
    return sort_key(item[0])


def as_rgb8(image: np.ndarray) -> np.ndarray:
    a = np.asarray(image)
    if a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    if a.ndim != 3 or a.shape[2] not in (3, 4):
        raise PhotoFaceError(f"an image must be greyscale, RGB or RGBA, got an array of shape {a.shape}")
    a = a[:, :, :3]
    if a.dtype != np.uint8:
        if np.issubdtype(a.dtype, np.integer):  # 16-bit PNGs and the like: scale the full range to 0..255
            scale = 255.0 / float(np.iinfo(a.dtype).max)
        else:  # floats: 0..1 (or already 0..255)
            scale = 255.0 if float(np.nanmax(a)) <= 1.0 else 1.0
        a = np.clip(np.rint(a.astype(np.float64) * scale), 0, 255).astype(np.uint8)
    return np.ascontiguousarray(a)


def load_image(ref: str, path: Path | None, where: str = "photo face") -> np.ndarray:
    """Read a PNG/JPEG (or the scikit-image demo portrait) as (H, W, 3) uint8."""
    if ref.startswith("skimage:"):
        name = ref.split(":", 1)[1]
        if name != "astronaut":
            raise PhotoFaceError(f"{where}: image: only skimage:astronaut is known, not {ref!r}")
        try:
            from skimage import data  # noqa: PLC0415  (optional extra)
        except ImportError:
            raise PhotoFaceError(
                f"{where}: image: the demo portrait needs scikit-image; install it with "
                "`pip install fba-studio[photo]`, or open a photo of your own"
            ) from None
        return as_rgb8(data.astronaut())
    import imageio.v3 as iio  # noqa: PLC0415

    if path is None or not path.is_file():
        raise PhotoFaceError(f"{where}: image: {path} does not exist")
    try:
        try:
            image = iio.imread(path, rotate=True)  # as a camera's EXIF orientation says it is shown
        except TypeError:  # a plugin without EXIF rotation
            image = iio.imread(path)
        return as_rgb8(image)
    except (OSError, ValueError) as e:
        raise PhotoFaceError(f"{where}: image: cannot read {path}: {e}") from None


def _pair(value: object, where: str) -> tuple[float, float]:
    if (
        not isinstance(value, list | tuple)
        or len(value) != 2
        or not all(isinstance(c, int | float) and not isinstance(c, bool) and np.isfinite(c) for c in value)
    ):
        raise PhotoFaceError(f"{where}: expected [x, y] as two finite numbers, got {value!r}")
    return float(value[0]), float(value[1])


def from_json(data: object, where: str = "photo face", source: Path | None = None) -> PhotoFace:
    """Validate a parsed photo-face document; every error names the file and the field."""
    PHOTO_FACE_FILE.check(data, where, PhotoFaceError)
    image = data.get("image")
    if not isinstance(image, str) or not image:
        raise PhotoFaceError(f"{where}: image: expected a path or 'skimage:astronaut', got {image!r}")
    size = data.get("image_size")
    if size is not None:
        w, h = _pair(size, f"{where}: image_size")
        if not (w >= 1 and h >= 1 and w == int(w) and h == int(h)):
            raise PhotoFaceError(f"{where}: image_size: expected two positive integers, got {size!r}")
        size = (int(w), int(h))
    view = data.get("view")
    if view is not None:
        if not isinstance(view, list) or len(view) != 4:
            raise PhotoFaceError(f"{where}: view: expected [x0, y0, x1, y1], got {view!r}")
        x0, y0 = _pair(view[:2], f"{where}: view")
        x1, y1 = _pair(view[2:], f"{where}: view")
        if not (x1 > x0 and y1 > y0):
            raise PhotoFaceError(f"{where}: view: x1 > x0 and y1 > y0 are needed, got {view!r}")
        view = (x0, y0, x1, y1)
    raw = data.get("points")
    if not isinstance(raw, dict):
        raise PhotoFaceError(f"{where}: points: expected an object of feature-point id -> [x, y]")
    points = {}
    for k, v in raw.items():
        if k not in PHOTO_POINT_IDS:
            why = "is hidden in a frontal photo" if k in HIDDEN_POINTS else "is no MPEG-4 feature point"
            raise PhotoFaceError(f"{where}: points.{k}: {k!r} {why}")
        points[k] = _pair(v, f"{where}: points.{k}")
    missing = [k for k in REQUIRED_POINTS if k not in points]
    if missing:
        raise PhotoFaceError(f"{where}: points: missing {', '.join(missing)} (needed for the wireframe and FAPU)")
    rig = data.get("rig", {})
    if not isinstance(rig, dict):
        raise PhotoFaceError(f"{where}: rig: expected an object of FAP name -> tweaks")
    for k, tweaks in rig.items():
        try:
            fap(k)
        except KeyError as e:
            raise PhotoFaceError(f"{where}: rig.{k}: {e.args[0]}") from None
        if not isinstance(tweaks, dict):
            raise PhotoFaceError(f"{where}: rig.{k}: expected an object such as {{\"R\": 30}}")
        for tk, tv in tweaks.items():
            if tk not in ("R", "scale"):
                raise PhotoFaceError(f"{where}: rig.{k}.{tk}: unknown tweak (known: R, scale)")
            if not isinstance(tv, int | float) or isinstance(tv, bool) or not tv > 0:
                raise PhotoFaceError(f"{where}: rig.{k}.{tk}: expected a positive number, got {tv!r}")
    poses = data.get("poses", {})
    if not isinstance(poses, dict):
        raise PhotoFaceError(f"{where}: poses: expected an object of pose name -> {{FAP name: value}}")
    for name, pose in poses.items():
        try:
            low_level_values(pose, f"poses.{name}")
        except ValueError as e:
            raise PhotoFaceError(f"{where}: {e}") from None
    face = PhotoFace(image, points, size, view, rig, poses, source)
    face.fapu()  # degenerate layouts fail here, naming the FAPU
    return face


def load_photo_face(path: "str | os.PathLike[str]") -> PhotoFace:
    path = Path(path)
    return from_json(read_json(path, PhotoFaceError), where=str(path), source=path)
