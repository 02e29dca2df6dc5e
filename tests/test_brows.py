"""Brows share out: left with right across the midline, brow with nose (issue 13)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from codec.faps import fap
from muscles.deform import Deformer
from muscles.rig import RigError
from muscles.rig_build import build_rig, load_face_and_rig
from muscles.rig_file import rig_from_dict
from muscles.surface import NASAL_SHARE


@pytest.fixture(scope="module")
def default():
    face, _ = load_face_and_rig()
    return Deformer(face, build_rig(face))


def _motion(d: Deformer, **vals: float) -> np.ndarray:
    return np.linalg.norm(d.deform(_values(**vals)) - d.points0, axis=1)


def _values(**vals: float) -> np.ndarray:
    f = np.zeros(68)
    for k, v in vals.items():
        f[fap(k).number - 1] = v
    return f


def _midline(d: Deformer) -> np.ndarray:
    p = d.points0
    return np.nonzero((np.abs(p[:, 0]) < 0.5) & (p[:, 2] > np.median(p[:, 2])))[0]


def test_both_inner_brows_raised_move_the_glabella_less_and_the_nose_bridge_little(default):
    d = default
    p, fp = d.points0, d.rig.feature_points
    moved = _motion(d, raise_l_i_eyebrow=300, raise_r_i_eyebrow=300)
    brow = moved[fp["4.1"]]
    mid = _midline(d)
    glabella = mid[np.argmin(np.abs(p[mid, 1] - p[fp["4.1"], 1]))]  # between the brows, at their height
    nose = d.rig.groups["nose"]
    top = nose[np.abs(p[nose, 0]) < 1.5]
    bridge = top[np.argmax(p[top, 1])]  # the top of the nose bridge
    assert moved[fp["4.2"]] == pytest.approx(brow)
    assert moved[glabella] <= brow  # was 1.33x (the two inner brows added up at the midline)
    assert moved[mid].max() <= brow * 1.001  # nowhere on the midline more than the brows
    # the nose's share of the brow at most (`muscles.surface.NASAL_SHARE`: the scanned browInnerUp_L lifts
    # the glabella 0.36–0.43 of the brow); was 89% when the brows' own falloff carried the nose
    assert moved[bridge] <= NASAL_SHARE * brow * 1.001


@pytest.mark.parametrize("side", ["l", "r"])
def test_a_brow_raised_evenly_moves_its_whole_line_evenly(default, side):
    """A brow's three FAPs at one value lift the brow line between its points as far as the points: each
    muscle's falloff is measured from the line, not from its own point (it sagged to 0.71 midway)."""
    d = default
    pts = ("4.1", "4.3", "4.5") if side == "l" else ("4.2", "4.4", "4.6")
    line = np.array([d.rig.fp_position(q, d.points0) for q in pts])
    moved = d.displacement(_values(**{f"raise_{side}_{k}_eyebrow": 200 for k in "imo"}))
    unit = d.unit[fap(f"raise_{side}_i_eyebrow").index] * 200
    p = d.points0
    for a, b in zip(line[:-1], line[1:]):
        for t in (0.25, 0.5, 0.75):
            near = np.argsort(np.linalg.norm(p - (a + t * (b - a)), axis=1))[:3]  # the skin at the line
            assert moved[near, 1].mean() == pytest.approx(unit, rel=0.08)


@pytest.mark.parametrize("name, point", [("raise_l_i_eyebrow", "4.1"), ("squeeze_l_eyebrow", "4.1"),
                                         ("raise_l_m_eyebrow", "4.3"), ("raise_r_i_eyebrow", "4.2")])  # fmt: skip
def test_a_one_sided_brow_fap_barely_moves_the_other_brow(default, name, point):
    d = default
    moved = _motion(d, **{name: 300})
    other = d.rig.groups["brow_r" if "_l_" in name else "brow_l"]
    assert moved[other].max() <= 0.05 * moved[d.rig.feature_points[point]]  # was 27% for the inner brow


def test_midline_rule_is_validated_and_carried_to_other_faces(default):
    d = json.loads(json.dumps(default.rig.to_dict()))
    i = next(k for k, m in enumerate(d["muscles"]) if m["name"] == "brow_l_inner")
    assert d["muscles"][i]["rules"]["midline"] > 0
    d["muscles"][i]["rules"]["midline"] = -1
    with pytest.raises(RigError, match=r"muscles\[\d+\]\.rules\.midline: must be >= 0"):
        rig_from_dict(d, "r.json")
    rig = default.rig
    again = build_rig(default.face, template=rig)
    assert again.muscle("brow_l_inner").rules.midline == pytest.approx(rig.muscle("brow_l_inner").rules.midline)
