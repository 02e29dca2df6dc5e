"""The head's turn blends down the whole neck (issue 13): no folds at ±30° yaw, ±20° pitch, nape included."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codec.faps import fap
from muscles.deform import Deformer
from muscles.faces.check import FaceChecker
from muscles.rig_build import load_face_and_rig

KIT = Path(__file__).resolve().parents[1].parent / "shared" / "fixtures" / "ict-facekit"
DEG = np.pi / 180 / 1e-5  # AU per degree


def _sliver(p: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Triangles narrower than 3% of their longest edge (the built-in throat has 0.26 x 13-21 mm slivers on
    its midline): a hair's turn flips them, they have no orientation to speak of."""
    a, b, c = p[tris[:, 0]], p[tris[:, 1]], p[tris[:, 2]]
    area2 = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    longest = np.max([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1), np.linalg.norm(a - c, axis=1)], 0)
    return area2 / np.maximum(longest, 1e-12) < 0.03 * longest


@pytest.fixture(scope="module", params=["built-in", "ict-facekit"])
def face(request):
    if request.param == "ict-facekit":
        if not (KIT / "generic_neutral_mesh.obj").is_file():
            pytest.skip(f"no ICT kit at {KIT}")
        mp = pytest.MonkeyPatch()
        mp.setenv("FBA_STUDIO_DATA", str(KIT))
        request.addfinalizer(mp.undo)
    f, rig = load_face_and_rig(None if request.param == "built-in" else request.param)
    d = Deformer(f, rig)
    return d, FaceChecker(d)


@pytest.mark.parametrize("name, deg", [("head_yaw", 30), ("head_yaw", -30), ("head_pitch", 20), ("head_pitch", -20),
                                       ("head_roll", 15)])  # fmt: skip
def test_head_turns_fold_no_neck_triangle(face, name, deg):
    d, ck = face
    v = np.zeros(68)
    v[fap(name).index] = deg * DEG
    q = d.deform(v)
    flipped = np.einsum("ij,ij->i", ck._normals(q, ck.tris), ck.n0) < 0
    slivers = _sliver(d.points0, ck.tris)
    assert not (flipped & ~slivers).any(), (name, deg, int(flipped.sum()))  # were 10 at 30° yaw (folds from 3.8°)


def test_the_turn_fades_over_the_whole_neck(face):
    d, _ = face
    neck = d.rig.groups[d.rig.head.neck_group]
    w = d.weights("head_yaw")[neck]
    y = d.points0[neck, 1]
    low = y <= y.min() + 0.03 * (y.max() - y.min())
    assert w[low].max() == 0.0  # the bottom rim stays
    mid = np.abs(y - (y.min() + y.max()) / 2) < 0.05 * (y.max() - y.min())
    assert 0.05 < np.median(w[mid]) < 0.95  # half way down the neck turns by part of the angle, not all or none
