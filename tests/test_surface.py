"""Skin slides over the skull (muscles.surface): a mouth corner pulled sideways takes the skin round the face."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from codec.faps import fap
from muscles.deform import Deformer
from muscles.rig_build import load_face_and_rig
from muscles.surface import (
    BULGE_FROM,
    BULGE_TO,
    NASAL_SHARE,
    SCALP_BULGE,
    SCALP_PEAK,
    SCALP_SHARE,
    SLIDING_FAPS,
    nasal_columns,
    scalp_columns,
)


@pytest.fixture(scope="module")
def default():
    face, rig = load_face_and_rig()
    return face, rig, Deformer(face, rig)


def test_a_corner_pulled_out_takes_the_cheek_back_round_the_face(default):
    face, rig, d = default
    f = fap("stretch_l_cornerlip")
    v = np.zeros(68)
    v[f.index] = 150
    disp = d.deform(v, couple=False) - d.points0  # the FAP's own column, without its outer twin's fill-in
    fp = rig.feature_points[f.feature_point]
    assert disp[fp, 0] == pytest.approx(150 * rig.fapu.MW, rel=0.02)  # along x exactly (the key invariant)
    moved = np.nonzero(np.abs(disp[:, 0]) > 0.5)[0]
    assert len(moved) > 10 and fp in moved
    # each vertex, the point included, goes back as the face's surface does there
    s = d._slope(moved)
    np.testing.assert_allclose(disp[moved, 2], disp[moved, 0] * s, atol=1e-9)
    assert disp[moved, 2].mean() < -0.5 and disp[fp, 2] < 0  # the face turns away there: the skin goes back


def test_the_point_slides_as_its_neighbours_do(default):
    """The corner's depth is its slope's, as its neighbours' are theirs: before, the point kept to its axis and
    its own slope was taken off within 0.25 MW0 of it (ICT-FaceKit's smiling corner then fitted 2.4 mm back
    for the scan's 9)."""
    face, rig, d = default
    n = SLIDING_FAPS[0]
    col = d.matrix[:, n - 1].tocoo()
    xs = {int(r // 3): val for r, val in zip(col.row, col.data) if r % 3 == 0}
    zs = {int(r // 3): val for r, val in zip(col.row, col.data) if r % 3 == 2}
    ids = np.array(sorted(xs))
    got = np.array([zs.get(int(i), 0.0) for i in ids])
    np.testing.assert_allclose(got, np.array([xs[i] for i in ids]) * d._slope(ids), atol=1e-12)
    fp = rig.feature_points[fap(n).feature_point]
    assert abs(zs[fp]) > 0.1 * abs(xs[fp])
    # vertical lip FAPs do not slide
    up = d.matrix[:, fap("raise_l_cornerlip").index].tocoo()
    assert not (up.row % 3 == 2).any()


def test_a_raised_brow_draws_the_scalp_forward_and_keeps_its_point(default):
    """The frontalis raises the brow and draws the scalp above its reach down and forward over the skull
    (`scalp_columns`); the brow's point moves along y only, nothing below the brow or behind the head moves."""
    face, rig, d = default
    f = fap("raise_l_i_eyebrow")
    v = np.zeros(68)
    v[f.index] = 200
    disp = d.deform(v) - d.points0
    c = d.points0[rig.feature_points[f.feature_point]]
    brow_rise = 200 * float(d.unit[f.index])  # ENS
    assert np.linalg.norm(disp[rig.feature_points[f.feature_point]] - [0, brow_rise, 0]) < 0.02 * brow_rise
    es0 = 1024.0 * float(rig.fapu.ES)
    dist = np.linalg.norm(d.points0 - c, axis=1)
    ring = (dist > 0.9 * SCALP_PEAK * es0) & (dist < 1.1 * SCALP_PEAK * es0)
    scalp = np.nonzero(ring & (d.points0[:, 1] > c[1] + 0.3 * es0))[0]
    assert len(scalp) > 5
    top = scalp[np.argmax(-disp[scalp, 1])]
    assert -disp[top, 1] > 0.2 * SCALP_SHARE * brow_rise  # down ...
    assert disp[scalp, 1].max() < 0.05 * brow_rise  # ... all of it (nowhere lifted that far up)
    assert disp[top, 2] > 0.0  # ... and forward, where the skull curves back
    # the slide runs along the face towards the brow's point (not sideways): down the forehead, forward on
    # the temples (the scalp's own rows: the brow's reach overlaps them along its line)
    slide = (scalp_columns(d)[:, f.index].toarray().ravel() * 200).reshape(-1, 3)
    moved = np.nonzero((dist > BULGE_TO * es0) & (np.linalg.norm(slide, axis=1) > 0.05 * SCALP_SHARE * brow_rise))[0]
    assert len(moved) > 5
    nrm = d._slope.normal(moved)
    to_c = (c - d.points0[moved]) - np.einsum("ij,ij->i", c - d.points0[moved], nrm)[:, None] * nrm
    assert np.abs(slide[:, 0]).max() == 0.0
    cos = np.einsum("ij,ij->i", slide[moved, 1:], to_c[:, 1:]) / (np.linalg.norm(slide[moved, 1:], axis=1)
                                                                  * np.linalg.norm(to_c[:, 1:], axis=1))  # fmt: skip
    assert cos.min() > 0.999
    assert np.ptp(np.arctan2(to_c[:, 2], -to_c[:, 1])) > 0.2  # (not all one way: the old −y was)
    # and out where the forehead is squeezed between the rising brow and the descending scalp, not beyond
    out = np.einsum("ij,ij->i", slide, d._slope.normal(np.arange(len(slide))))
    mid = (np.abs(dist - 0.5 * (BULGE_FROM + BULGE_TO) * es0) < 0.05 * es0) & (d.points0[:, 1] > c[1] + 0.2 * es0)
    assert out[mid].max() > 0.5 * SCALP_BULGE * SCALP_SHARE * brow_rise
    assert np.abs(out[dist > BULGE_TO * es0]).max() < 0.1 * SCALP_BULGE * SCALP_SHARE * brow_rise
    below = d.points0[:, 1] < c[1] - 0.5 * es0
    # but the nose and the brow's fade zone round it come up with the inner brow (`nasal_columns`, next test)
    nose = cKDTree(d.points0[rig.groups["nose"]]).query(d.points0)[0] < rig.muscle("brow_l_inner").rules.fade["nose"]
    assert np.abs(disp[below & ~nose]).max() == 0.0


def test_a_raised_inner_brow_draws_the_nose_up_less_than_itself(default):
    """The inner brow's rise lifts the skin of the nose by `NASAL_SHARE` of it, only upwards, fading out to
    nothing at the nose's bottom; the other FAPs of the brow (its middle) leave the nose still. Before
    `nasal_columns`, the brows faded out towards the nose and the nose did not move at all."""
    face, rig, d = default
    f = fap("raise_l_i_eyebrow")
    v = np.zeros(68)
    v[f.index] = 200
    disp = d.deform(v) - d.points0
    rise = 200 * float(d.unit[f.index])
    p, nose = d.points0, np.asarray(rig.groups["nose"])
    side = nose[(p[nose, 0] > 2.0) & (p[nose, 1] > np.percentile(p[nose, 1], 60))]  # its upper left side
    assert len(side) > 5
    assert disp[side, 1].max() > 0.5 * NASAL_SHARE * rise
    assert disp[nose, 1].max() <= NASAL_SHARE * rise * 1.001 + 1e-9
    assert np.abs(disp[nose][:, [0, 2]]).max() < 1e-9
    bottom = nose[p[nose, 1] < p[nose, 1].min() + 0.5]
    assert np.abs(disp[bottom]).max() < 0.05 * NASAL_SHARE * rise
    # the skin round the nose that comes up with it fades out towards the still upper lid by the brow's own
    # fade: without it the built-in face's skin between the nose and the inner corner of the eye creased in
    # anger (52.9° over one edge, 49.6° without the nose's rise: bench_creases --brows)
    up = nasal_columns(d)[:, f.index].toarray().ravel()[1::3]
    inner = rig.muscle("brow_l_inner")
    lid = inner.rules.fade.pop("eyelid_upper_l")
    try:
        unfaded = nasal_columns(Deformer(face, rig))[:, f.index].toarray().ravel()[1::3]
    finally:
        inner.rules.fade["eyelid_upper_l"] = lid
    to_lid = cKDTree(p[rig.groups["eyelid_upper_l"]]).query(p)[0]
    near = (to_lid < lid) & (unfaded > 0)
    assert near.sum() > 3
    np.testing.assert_allclose(up[near], unfaded[near] * (1 - np.cos(to_lid[near] / lid * np.pi / 2)), rtol=1e-9)
    np.testing.assert_allclose(up[~near], unfaded[~near], rtol=1e-9)
    v[:] = 0
    v[fap("raise_l_m_eyebrow").index] = 200
    assert np.abs((d.deform(v) - d.points0)[nose[p[nose, 1] < p[nose, 1].max() - 5.0]]).max() < 1e-9
