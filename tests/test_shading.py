"""The viewport's baked lighting (editor.view.shading), held to plain formulations of it: its fast paths
(scalar gathers by ``take``, the specular power by squaring, the colours lit as one flat array) must not
change what is drawn."""

from __future__ import annotations

import numpy as np
import pytest

from editor.view.shading import Material, VertexNormals, shade
from muscles.faces.mesh import load_face


def _reference_normals(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    a, b, c = (p[triangles[:, k]] for k in range(3))
    n = np.zeros_like(p)
    tri_n = np.cross(b - a, c - a)
    for k in range(3):
        np.add.at(n, triangles[:, k], tri_n)
    return (n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)).T


def _reference_shade(base, normals, camera_position, focal_point, m: Material) -> np.ndarray:
    to_light = np.asarray(camera_position, float) - np.asarray(focal_point, float)
    to_light /= np.linalg.norm(to_light)
    d = np.abs(to_light @ normals)
    diffuse = m.ambient + m.diffuse * m.light * d
    lit = base * diffuse[:, None] + (255.0 * m.specular * m.light * d**m.specular_power)[:, None]
    return np.clip(lit, 0, 255).astype(np.uint8)


@pytest.fixture(scope="module")
def face():
    return load_face()


def test_vertex_normals_are_the_area_weighted_sums_of_the_triangles(face):
    tri = np.asarray(face.triangles)
    pts = face.points + np.random.default_rng(1).normal(scale=0.3, size=face.points.shape)
    got = VertexNormals(tri, len(pts))(pts)
    assert got.shape == (3, len(pts))
    used = np.unique(tri)
    assert np.abs(got[:, used] - _reference_normals(pts, tri)[:, used]).max() < 1e-4


@pytest.mark.parametrize("power", [20.0, 1.0, 7.0, 12.5])
def test_shading_matches_the_headlight_formula(face, power):
    rng = np.random.default_rng(2)
    base = rng.integers(0, 256, size=(len(face.points), 3)).astype(np.uint8)
    normals = rng.normal(size=(3, len(face.points))).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=0)
    m = Material(specular=0.4, specular_power=power)
    out = np.zeros_like(base)
    assert shade(base, normals, (30.0, 50.0, 400.0), (0.0, 10.0, 0.0), m, out=out) is out
    want = _reference_shade(base, normals, (30.0, 50.0, 400.0), (0.0, 10.0, 0.0), m)
    assert np.abs(out.astype(int) - want).max() <= 1  # float32 against float64: a rounding apart at most
    assert (out != want).mean() < 0.01


def test_normals_after_a_partial_motion_are_those_computed_afresh(face):
    """The second call redoes only the triangles that moved: the result must be the whole computation's, to
    the bit, whether a region moved, nothing did, a single vertex did, or most of the face (the full path)."""
    tri = np.asarray(face.triangles)
    rng = np.random.default_rng(3)
    p0 = face.points + rng.normal(scale=0.3, size=face.points.shape)
    nose = np.linalg.norm(face.points - face.points[np.argmax(face.points[:, 2])], axis=1)
    near_nose = nose <= np.sort(nose)[800]  # the 800 vertices nearest the nose's tip (4% of the face)
    frames, moves = [p0.copy()], [None]
    for move in (near_nose, np.zeros(len(p0), bool), np.arange(len(p0)) == int(np.flatnonzero(near_nose)[0]),
                 np.ones(len(p0), bool), near_nose):  # fmt: skip
        q = frames[-1].copy()
        q[move] += rng.normal(scale=0.5, size=(int(move.sum()), 3))
        frames.append(q)
        moves.append(move)
    normals = VertexNormals(tri, len(p0))
    partial = 0
    for q, move in zip(frames, moves):
        got = normals(q)
        if normals.changed is not None:  # the corners of the triangles that moved, no more
            partial += 1
            assert np.array_equal(normals.changed, np.unique(tri[move[tri].any(axis=1)]))
        assert np.array_equal(got, VertexNormals(tri, len(p0))(q))
    assert partial == 4  # the region (twice), nothing, the one vertex; the whole face moved goes the full way
