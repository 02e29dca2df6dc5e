"""Fit all of a photo's feature points from the few anchors a person clicks.

The default face (`muscles.faces.mesh.load_face()`), seen from the front, is a layout of every feature point.
A thin-plate spline with an affine part (2-D), through the anchors clicked on the photo (both pupils,
nose tip, both outer mouth corners, chin), carries that layout onto the photo: the anchors land exactly
where they were clicked, every other point follows smoothly, and a person then drags what is off.

Why a thin plate and not only a similarity: faces differ in proportions (a long chin, a wide mouth), and
six anchors are enough to bend the layout to them; with the anchors of an exact scaled copy of the layout
the spline is that similarity, so nothing is bent without need.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.interpolate import RBFInterpolator

from muscles.photo.face import ANCHOR_IDS, PHOTO_POINT_IDS, PhotoFaceError

_LAYOUT: dict[str, np.ndarray] | None = None


def default_layout() -> dict[str, np.ndarray]:
    """The default face's feature points seen from the front, in image-like axes (x right, y down), model units."""
    global _LAYOUT
    if _LAYOUT is None:
        from muscles.faces.mesh import load_face  # noqa: PLC0415

        pos = load_face().fp_positions()
        # seen from the front: the face's left (+x) is on the viewer's right, up (+y) is up: y flips for images
        _LAYOUT = {
            k: np.array([float(v[0]), -float(v[1])])
            for k, v in pos.items()
            if k in PHOTO_POINT_IDS and on_its_side(k, float(v[0]))
        }
    return _LAYOUT


def on_its_side(fp: str, x: float) -> bool:
    """False for an ear point on the wrong side of the face (odd 10.x are the left ear, at x > 0).

    A layout that puts an ear point on the other side would fold the fitted points; such points are left
    out of the fit (a person can see that the ears are missing, not that they are mirrored).
    """
    group, index = (int(t) for t in fp.split("."))
    if group != 10:
        return True
    return x > 0 if index % 2 else x < 0


def fit_points(
    anchors: Mapping[str, "tuple[float, float] | np.ndarray"],
    layout: Mapping[str, np.ndarray] | None = None,
    image_size: tuple[int, int] | None = None,
) -> dict[str, tuple[float, float]]:
    """All photo feature points from the anchors (fp id -> (x, y) pixels); the anchors are kept exactly.

    Points the fit would put outside the image are pulled onto its edge (a person drags them anyway).
    """
    layout = default_layout() if layout is None else {k: np.asarray(v, dtype=np.float64) for k, v in layout.items()}
    missing = [k for k in ANCHOR_IDS if k not in anchors]
    if missing:
        raise PhotoFaceError(f"fitting the feature points needs the anchors {', '.join(missing)}")
    unknown = [k for k in anchors if k not in layout]
    if unknown:
        raise PhotoFaceError(f"anchors {', '.join(unknown)} are not in the default face's layout")
    ids = list(anchors)
    src = np.array([layout[k] for k in ids])
    dst = np.array([np.asarray(anchors[k], dtype=np.float64) for k in ids])
    if np.linalg.matrix_rank(np.c_[np.ones(len(dst)), dst - dst.mean(axis=0)], tol=1e-6) < 3:
        raise PhotoFaceError("the anchors lie on one line: click both pupils, the nose tip, the mouth corners and chin")
    if np.linalg.det(_affine(src, dst)[:2, :2]) <= 0:
        raise PhotoFaceError(
            "the anchors are mirrored (left and right swapped?): the face's left pupil 3.5 is on the viewer's right"
        )
    warp = RBFInterpolator(src, dst, kernel="thin_plate_spline", degree=1)
    keys = [k for k in PHOTO_POINT_IDS if k in layout]
    out_xy = warp(np.array([layout[k] for k in keys]))
    if image_size is not None:
        w, h = image_size
        out_xy[:, 0] = np.clip(out_xy[:, 0], 1.0, w - 2.0)
        out_xy[:, 1] = np.clip(out_xy[:, 1], 1.0, h - 2.0)
    out = {k: (float(x), float(y)) for k, (x, y) in zip(keys, out_xy)}
    for k in ids:  # exactly where they were clicked
        out[k] = (float(dst[ids.index(k), 0]), float(dst[ids.index(k), 1]))
    return out


def _affine(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Least-squares 2-D affine map (3x2 with the translation in the last row) from src to dst."""
    a = np.c_[src, np.ones(len(src))]
    m, *_ = np.linalg.lstsq(a, dst, rcond=None)
    return m
