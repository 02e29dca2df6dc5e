"""Fits to the ICT-FaceKit expression shapes (the kit's scans, same vertices as its neutral head).

The kit's files are read from ``../shared/fixtures/ict-facekit``; the tests skip, saying why, where absent.
What must hold whatever the rig's sizes: every shape fits better than the neutral face, the fitted FAPs are
the ones the shape is about, and a one-sided shape gives one-sided FAPs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codec.faps import fap

KIT_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "fixtures" / "ict-facekit"
SHAPES = ("jawOpen", "mouthSmile_L", "eyeBlink_L", "browInnerUp_L", "mouthPucker")


@pytest.fixture(scope="module")
def ict(tmp_path_factory):
    if not (KIT_DIR / "generic_neutral_mesh.obj").is_file():
        pytest.skip(f"ICT-FaceKit fixtures not found at {KIT_DIR}")
    from muscles.deform import Deformer
    from muscles.fidelity.fit import Fitter, load_target
    from muscles.rig_build import load_face_and_rig

    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("FBA_STUDIO_DATA", str(KIT_DIR))
        mp.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("cache")))
        face, rig = load_face_and_rig("ict-facekit")
    fitter = Fitter(Deformer(face, rig), refine=False)
    fits = {n: fitter.fit(load_target(KIT_DIR / f"{n}.obj", face)) for n in SHAPES}
    return face, fitter, fits


def test_every_fit_is_a_face_that_holds_together(ict):
    """The closest poses to the scanned jawOpen and pucker fold the skin (without the guard: 67 and 2 triangles,
    the lower lip lowered below the teeth); each fit is held back until it folds nothing."""
    face, fitter, fits = ict
    for n, res in fits.items():
        assert fitter.checker.defects(res.points).fold_free, n
    assert fits["jawOpen"].held and not fits["eyeBlink_L"].held


def _v(res, name: str) -> float:
    return float(res.faps[fap(name).number - 1])


def test_every_shape_fits_better_than_neutral(ict):
    face, fitter, fits = ict
    for n, res in fits.items():
        assert 0.0 < res.relative < 0.8, n
        assert res.rms_mm > 0 and res.moved.any()


def test_the_shapes_fit_the_faps_they_are_about(ict):
    face, fitter, fits = ict
    assert _v(fits["jawOpen"], "open_jaw") > 300
    assert _v(fits["mouthPucker"], "push_t_lip") > 100 and _v(fits["mouthPucker"], "push_b_lip") > 100
    assert _v(fits["eyeBlink_L"], "close_t_l_eyelid") > 500


def test_one_sided_shapes_give_one_sided_faps(ict):
    face, fitter, fits = ict
    pairs = {"eyeBlink_L": ("close_t_l_eyelid", "close_t_r_eyelid"),
             "mouthSmile_L": ("raise_l_cornerlip_o", "raise_r_cornerlip_o"),
             "browInnerUp_L": ("raise_l_i_eyebrow", "raise_r_i_eyebrow")}  # fmt: skip
    for shape, (left, right) in pairs.items():
        assert _v(fits[shape], left) > 5 * max(abs(_v(fits[shape], right)), 1.0), shape
    # the symmetric shapes stay symmetric
    for shape in ("jawOpen", "mouthPucker"):
        assert _v(fits[shape], "stretch_l_cornerlip") == pytest.approx(_v(fits[shape], "stretch_r_cornerlip"),
                                                                        abs=1.0)  # fmt: skip


def test_the_shapes_are_read_in_the_kit_order_and_in_mm(ict):
    face, fitter, fits = ict
    from muscles.fidelity.fit import read_obj_vertices

    raw = read_obj_vertices(KIT_DIR / "eyeBlink_L.obj")
    assert len(raw) == face.n_vertices == 26719
    teeth = np.arange(17039, 21451)  # the kit's teeth (its README's ranges) do not blink: same vertex, same place
    assert np.abs(raw[teeth] * 10.0 - face.points[teeth]).max() < 2e-3  # the shapes are printed to 1e-4 cm


def test_tuning_never_keeps_sizes_that_fold_a_check_pose(ict):
    """Sizes tuned to the five scans (all at their bounds, as a 150 s tuning ends) folded disgust (20 triangles)
    and CH, oh, ou (2 each) on the ICT head: the tuner now refuses a change that folds a pose the built rig
    holds clean, and its search ends on sizes that hold together."""
    from muscles.fidelity.fit import load_target
    from muscles.fidelity.tune import BOUNDS, Tuner

    face, fitter, fits = ict
    targets = {n: load_target(KIT_DIR / f"{n}.obj", face) for n in ("mouthSmile_L", "mouthPucker")}
    tuner = Tuner(face, fitter.deformer.rig, targets, muscles=["mouth_upper", "mouth_lower", "jaw", "chin",
                                                               "cheek_l_puff", "cheek_l_lift"])  # fmt: skip
    assert tuner.holds_together() and {"disgust", "CH", "ou"} <= set(tuner.poses)
    for k in tuner.knobs:  # every knob at its upper bound
        assert tuner._set(k, np.log(BOUNDS[k.param][1]))
    assert not tuner.holds_together()
    for k in tuner.knobs:
        tuner._set(k, 0.0)
    report = tuner.run(budget_s=20)
    assert tuner.holds_together()
    assert np.mean(report.after) <= np.mean(report.before) + 1e-9


def test_a_target_tunes_only_the_muscles_its_fit_uses(ict):
    """The blink's fit sends the brows −3 of 900: tuned on the other four shapes, the brows' radii had grown
    × 1.2–1.4 for the blink's sake, and the raised brow then fitted worse than with the built rig (0.494
    against 0.446). A knob now moves only if a training fit uses its muscles' FAPs (`USED_SHARE`)."""
    from muscles.fidelity.fit import load_target
    from muscles.fidelity.tune import Tuner

    face, fitter, fits = ict
    targets = {"eyeBlink_L": load_target(KIT_DIR / "eyeBlink_L.obj", face)}
    tuner = Tuner(face, fitter.deformer.rig, targets, muscles=["brow_l_middle", "brow_l_outer", "eyelid_upper_l"])
    report = tuner.run(budget_s=30)
    factors = {k.label: k.factor() for k in tuner.knobs}
    assert factors["brow_l_middle/brow_r_middle.radius"] == 1.0 and factors["brow_l_outer/brow_r_outer.radius"] == 1.0
    assert factors["eyelid_upper_l/eyelid_upper_r.outer_ratio"] != 1.0  # the lid, which the blink uses, is tuned
    assert report.after[0] <= report.before[0]
