"""The head's turn blends down the whole neck (issue 13): no folds at ±30° yaw, ±20° pitch, nape included;
the built-in head's under-chin and throat have no seam (no slivers, no crease in the shading)."""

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
    # were 10 at 30° yaw on the ICT head (folds from 3.8°), and 3-4 slivers down the built-in throat
    assert not flipped.any(), (name, deg, int(flipped.sum()), np.round(d.points0[ck.tris[flipped]].mean(axis=1)))


def test_the_turn_fades_over_the_whole_neck(face):
    d, _ = face
    neck = d.rig.groups[d.rig.head.neck_group]
    w = d.weights("head_yaw")[neck]
    y = d.points0[neck, 1]
    low = y <= y.min() + 0.03 * (y.max() - y.min())
    assert w[low].max() == 0.0  # the bottom rim stays
    mid = np.abs(y - (y.min() + y.max()) / 2) < 0.05 * (y.max() - y.min())
    assert 0.05 < np.median(w[mid]) < 0.95  # half way down the neck turns by part of the angle, not all or none


def _chin_and_throat(face):
    """Skin triangles from the chin (15 mm above 2.1) down to 15 mm above the neck's bottom cut."""
    p, t = face.points, face.triangles
    skin = np.zeros(len(p), bool)
    skin[face.groups["skin"]] = True
    t = t[skin[t].all(axis=1)]
    y = p[t].mean(axis=1)[:, 1]
    top, bottom = p[face.feature_points["2.1"], 1] + 15.0, p[face.groups["neck"], 1].min() + 15.0
    return t[(y < top) & (y > bottom)]


def test_the_built_in_under_chin_and_throat_have_no_seam():
    """The ray fan put the throat's columns 0.4 mm apart and its rows 10-26 mm apart: slivers whose normals
    turned by up to 32° between neighbours 1 mm apart, a dark line down the throat. Now the region is welded
    (every edge between two triangles), has no sliver, and its shading turns as a surface does."""
    face, _ = load_face_and_rig()
    p, t = face.points, _chin_and_throat(face)
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    inner = np.ones(len(edges), bool)  # edges on the region's own top and bottom border have one triangle here
    y = p[edges].mean(axis=1)[:, 1]
    ys = p[t].mean(axis=1)[:, 1]
    inner &= (y < ys.max() - 6.0) & (y > ys.min() + 6.0)
    _, count = np.unique(edges[inner], axis=0, return_counts=True)
    assert set(count.tolist()) == {2}  # no unwelded vertex, no open or doubled edge
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    n = np.cross(b - a, c - a)
    longest = np.max([np.linalg.norm(b - a, axis=1), np.linalg.norm(c - b, axis=1), np.linalg.norm(a - c, axis=1)], 0)
    assert (np.linalg.norm(n, axis=1) / longest**2).min() > 0.05  # height over longest edge: was 0.01
    vn = np.zeros_like(p)
    for k in range(3):
        np.add.at(vn, t[:, k], n)
    vn /= np.maximum(np.linalg.norm(vn, axis=1, keepdims=True), 1e-12)
    e = np.unique(edges, axis=0)
    mid = p[e].mean(axis=1)
    front = e[(np.abs(mid[:, 0]) < 20) & (mid[:, 2] > 20)]  # under the chin and down the throat
    turn = np.arccos(np.clip(np.sum(vn[front[:, 0]] * vn[front[:, 1]], axis=1), -1, 1))
    per_mm = turn / np.linalg.norm(p[front[:, 0]] - p[front[:, 1]], axis=1)
    assert per_mm.max() < 0.25, per_mm.max()  # rad per mm; was 0.61 on the throat's midline
