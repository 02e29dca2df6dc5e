"""The state of placing feature points on a photo, with no Qt (the dialog only shows and edits it).

The flow: open a picture; click the anchors in order (both pupils, nose tip, both outer mouth corners,
chin); the rest of the points are fitted from the default face's layout (`muscles.photo.fit`); drag any
point to correct it; save as a photo-face file. Keeping this outside Qt lets the whole flow be replayed
and tested headless.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from psygnal import Signal

from muscles.photo.face import (
    ANCHOR_IDS,
    DEMO_IMAGE,
    PhotoFace,
    PhotoFaceError,
    as_rgb8,
    from_json,
    load_image,
    load_photo_face,
)
from muscles.photo.fit import fit_points

#: What to tell a person for each anchor (the face's left is on the viewer's right).
ANCHOR_PROMPTS = {
    "3.5": "the pupil of the face's LEFT eye (on your right)",
    "3.6": "the pupil of the face's RIGHT eye (on your left)",
    "9.3": "the tip of the nose",
    "8.3": "the face's LEFT mouth corner (on your right)",
    "8.4": "the face's RIGHT mouth corner (on your left)",
    "2.1": "the bottom of the chin",
}


class PlacementModel:
    """Image, anchors clicked so far, and all feature points once fitted (fp id -> (x, y) pixels)."""

    changed = Signal(str)  # a feature point id, or "" when everything changed

    def __init__(self) -> None:
        self.image_ref: str | None = None
        self.image: np.ndarray | None = None
        self.anchors: dict[str, tuple[float, float]] = {}
        self.points: dict[str, tuple[float, float]] = {}
        self.rig: dict = {}
        self.poses: dict = {}
        self.view: tuple[float, float, float, float] | None = None
        self.path: Path | None = None
        self.modified = False

    # -- the picture ----------------------------------------------------------------------------------
    def open_image(self, path: "str | os.PathLike[str]") -> None:
        p = Path(path)
        self.set_image(str(p.resolve()), load_image(str(p), p, where=str(p)))

    def open_demo(self) -> None:
        """The scikit-image astronaut (needs the photo extra)."""
        self.set_image(DEMO_IMAGE, load_image(DEMO_IMAGE, None, where="demo photo"))

    def set_image(self, ref: str, image: np.ndarray) -> None:
        self.image_ref = ref
        self.image = as_rgb8(image)
        self.anchors, self.points, self.path, self.view = {}, {}, None, None
        self.modified = True
        self.changed.emit("")

    @property
    def size(self) -> tuple[int, int]:
        if self.image is None:
            raise PhotoFaceError("no photo is open")
        return self.image.shape[1], self.image.shape[0]

    # -- anchors and points -----------------------------------------------------------------------------
    @property
    def next_anchor(self) -> str | None:
        """The anchor to click next, or None when the points are placed (fitted or loaded)."""
        if self.image is None or self.points:
            return None
        for k in ANCHOR_IDS:
            if k not in self.anchors:
                return k
        return None

    def prompt(self) -> str:
        if self.image is None:
            return "Open a portrait photo (File > Open image…)."
        k = self.next_anchor
        if k is not None:
            i = ANCHOR_IDS.index(k) + 1
            return f"Click {ANCHOR_PROMPTS[k]} ({k}), anchor {i} of {len(ANCHOR_IDS)}."
        return "Drag any point to correct it, then save the photo face."

    def click(self, x: float, y: float) -> str | None:
        """Place the next anchor at (x, y); after the last one every point is fitted. Returns the anchor id."""
        k = self.next_anchor
        if k is None:
            return None
        self._check_inside(k, x, y)
        self.anchors[k] = (float(x), float(y))
        self.modified = True
        if self.next_anchor is None:
            try:
                self.points = fit_points(self.anchors, image_size=self.size)
            except PhotoFaceError:
                del self.anchors[k]  # click the last anchor again (or restart)
                raise
            self.changed.emit("")
        else:
            self.changed.emit(k)
        return k

    def restart(self) -> None:
        """Forget the anchors and points (click again from the first anchor)."""
        self.anchors, self.points = {}, {}
        self.modified = True
        self.changed.emit("")

    def move(self, fp: str, x: float, y: float) -> None:
        if fp not in self.points:
            raise PhotoFaceError(f"no feature point {fp} is placed")
        self._check_inside(fp, x, y)
        self.points[fp] = (float(x), float(y))
        if fp in self.anchors:
            self.anchors[fp] = (float(x), float(y))
        self.modified = True
        self.changed.emit(fp)

    def _check_inside(self, fp: str, x: float, y: float) -> None:
        w, h = self.size
        if not (0 < x < w - 1 and 0 < y < h - 1):
            raise PhotoFaceError(f"point {fp}: ({x:.1f}, {y:.1f}) is outside the {w}x{h} image")

    # -- the file ---------------------------------------------------------------------------------------
    def photo_face(self) -> PhotoFace:
        """The placed points as a validated PhotoFace (errors name the field)."""
        if self.image is None or self.image_ref is None:
            raise PhotoFaceError("no photo is open")
        if not self.points:
            raise PhotoFaceError(f"the points are not placed yet: {self.prompt()}")
        doc = {"format": "fba-photo-face", "version": 1, "image": self.image_ref,
               "image_size": list(self.size), "points": {k: list(v) for k, v in self.points.items()}}  # fmt: skip
        if self.view is not None:
            doc["view"] = list(self.view)
        if self.rig:
            doc["rig"] = self.rig
        if self.poses:
            doc["poses"] = self.poses
        face = from_json(doc, where="placed points", source=self.path)
        face.set_image(self.image)
        return face

    def save(self, path: "str | os.PathLike[str]") -> Path:
        face = self.photo_face()
        face.save(path)
        self.path = Path(path)
        self.modified = False
        return self.path

    def load(self, path: "str | os.PathLike[str]") -> None:
        face = load_photo_face(path)
        image = face.image()
        self.image_ref = face.image_ref if face.image_ref.startswith("skimage:") else str(face.image_path())
        self.image = image
        self.points = dict(face.points)
        self.anchors = {k: face.points[k] for k in ANCHOR_IDS if k in face.points}
        self.rig, self.poses, self.view = dict(face.rig), dict(face.poses), face.view
        self.path = Path(path)
        self.modified = False
        self.changed.emit("")
