"""Tuning muscle sizes to target shapes (muscles.fidelity.tune) and `fba face tune`, on the built-in face.

The targets are made by a "true" rig whose muscles are sized differently from the built one: tuning the
built rig must bring the residual down, move the right knobs the right way, keep every knob within its
bounds and keep every FAP supported (the key invariant)."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from codec.faps import fap
from muscles.cli.face import mesh_bytes
from muscles.cli.main import main as fba
from muscles.deform import Deformer
from muscles.faces.check import FaceChecker
from muscles.fidelity.tune import BOUNDS, Tuner, twin_name
from muscles.rig_build import load_face_and_rig
from muscles.rig_file import load_rig


def _pose(d: Deformer, **values) -> np.ndarray:
    x = np.zeros(68)
    for k, v in values.items():
        x[fap(k).number - 1] = v
    return d.deform(x)


@pytest.fixture(scope="module")
def truth_targets():
    face, rig = load_face_and_rig()
    truth = copy.deepcopy(rig)
    for name in ("cheek_l_lift", "cheek_r_lift"):
        truth.muscle(name).radius *= 1.3
    truth.muscle("jaw").radius *= 1.15  # (× 0.85 folds aa: the tuner refuses sizes that fold a check pose)
    d = Deformer(face, truth)
    targets = {  # faces that hold together (a torn target is fitted by a clean pose: `Fitter.hold_together`)
        "smile_l": _pose(d, raise_l_cornerlip=250, stretch_l_cornerlip=150, lift_l_cheek=120),
        "jaw": _pose(d, open_jaw=400),
        "smile_r": _pose(d, raise_r_cornerlip=200, stretch_r_cornerlip=120, lift_r_cheek=110),
    }
    ck = FaceChecker(d)
    assert all(ck.defects(t).fold_free for t in targets.values())
    return face, rig, targets


def test_twin_names():
    assert twin_name("brow_l_inner") == "brow_r_inner" and twin_name("eyelid_upper_r") == "eyelid_upper_l"
    assert twin_name("jaw") == "jaw" and twin_name("mouth_lower") == "mouth_lower"


def test_tuning_recovers_the_true_sizes_and_lowers_the_residual(truth_targets):
    face, rig, targets = truth_targets
    tuner = Tuner(face, rig, targets)
    steps = []  # the full fits before and after the search report their steps (the editor's progress dialog)
    report = tuner.run(budget_s=300, fit_progress=steps.append)
    # (and the full fits that check each moved size: `Tuner.give_back`)
    assert [str(p) for p in steps].count("fitting the FAPs") >= 2 * len(targets)
    assert sum(report.after) < 0.5 * sum(report.before)
    assert max(report.after) < 0.1
    tuned = tuner.rig
    assert tuned.muscle("cheek_l_lift").radius == tuned.muscle("cheek_r_lift").radius  # twins tuned together
    assert tuned.muscle("cheek_l_lift").radius / rig.muscle("cheek_l_lift").radius == pytest.approx(1.3, abs=0.08)
    assert tuned.muscle("jaw").radius / rig.muscle("jaw").radius == pytest.approx(1.15, abs=0.06)
    assert tuner.holds_together()
    assert rig.muscle("jaw").radius != tuned.muscle("jaw").radius  # the rig passed in is left alone
    for k in tuner.knobs:
        lo, hi = BOUNDS[k.param]
        assert lo - 1e-9 <= k.factor() <= hi + 1e-9
    assert Deformer(face, rig).supported_faps <= tuner.deformer.supported_faps


def test_full_fits_take_the_built_sizes_back_when_the_tuned_ones_fit_worse(truth_targets, monkeypatch):
    """The search sees linear fits, which may prefer sizes the full (guarded) fits do not. Here it is misled on
    purpose (its objective rewards a smaller jaw; the target's is larger): the full fits sum worse with what it
    found, so the built sizes come back whole, whatever `give_back` would find one size at a time (on the ICT
    head it found nothing to give back while the tuned sizes fitted the five scans worse in sum: 1.978 against
    the built rig's 1.967)."""
    face, rig, targets = truth_targets
    tuner = Tuner(face, rig, {"jaw": targets["jaw"]}, muscles=["jaw"])
    (knob,) = tuner.knobs
    tried = []
    monkeypatch.setattr(tuner, "objective", lambda names=None: (tried.append(knob.factor()), knob.log_factor)[1])
    monkeypatch.setattr(tuner, "give_back", lambda *a: False)
    report = tuner.run(budget_s=60)
    assert min(tried) < 0.8  # the search did shrink it (to × 0.73: the full fit 0.037 → 0.094)
    assert tuner.rig.muscle("jaw").radius == rig.muscle("jaw").radius and report.changes == []
    assert report.after[0] == report.before[0]


def test_full_fits_give_back_a_size_the_search_got_wrong(truth_targets, monkeypatch):
    """Where the tuned sizes fit better as a whole, each moved size in turn goes back to the built one if the
    full fits are better so: misled, the search shrinks the jaw (× 0.85; shrunk to its bound, × 0.7, the jaw's
    fit alone costs more than the cheek gives the smile, and the built sizes come back whole) and grows the cheek
    to about the target's × 1.3; the jaw goes back, the cheek stays."""
    import math  # noqa: PLC0415

    face, rig, targets = truth_targets
    tuner = Tuner(face, rig, {n: targets[n] for n in ("smile_l", "jaw")}, muscles=["jaw", "cheek_l_lift"])
    jaw, cheek = sorted(tuner.knobs, key=lambda k: k.label != "jaw.radius")
    monkeypatch.setattr(tuner, "objective", lambda names=None: (jaw.log_factor - math.log(0.85)) ** 2
                        + (cheek.log_factor - math.log(1.3)) ** 2)  # fmt: skip
    searched = []
    monkeypatch.setattr(tuner, "give_back", lambda *a, _g=tuner.give_back: (searched.append(
        (jaw.factor(), cheek.factor())), _g(*a))[1])  # fmt: skip
    report = tuner.run(budget_s=60)
    assert searched[0][0] < 0.9 and searched[0][1] > 1.2  # what the search found
    assert jaw.factor() == 1.0 and cheek.factor() == pytest.approx(1.3, abs=0.05)
    assert [label for label, _ in report.changes] == [cheek.label]
    assert sum(report.after) < sum(report.before)


def test_held_out_target_is_reported_not_tuned_on(truth_targets):
    face, rig, targets = truth_targets
    tuner = Tuner(face, rig, targets, muscles=["cheek_l_lift", "jaw", "mouth_upper"])
    assert {k.label for k in tuner.knobs} == {"cheek_l_lift/cheek_r_lift.radius", "jaw.radius",
                                              "mouth_upper.outer_ratio", "mouth_upper.ellipse"}  # fmt: skip
    report = tuner.run(train=["smile_l", "jaw"], budget_s=300)
    i = report.names.index("smile_r")
    # the right smile was never seen, yet the left one taught the cheek's size on both sides
    assert report.after[i] < 0.5 * report.before[i]


def test_cli_tune_writes_a_loadable_rig(truth_targets, tmp_path, capsys):
    face, rig, targets = truth_targets
    paths = []
    for name in ("smile_l", "jaw"):
        p = tmp_path / f"{name}.obj"
        p.write_bytes(mesh_bytes(targets[name], face.triangles, face.colors, "obj"))
        paths.append(str(p))
    out = tmp_path / "rigs" / "tuned.json"
    out.parent.mkdir()
    assert fba(["face", "tune", *paths, "--out", str(out), "--hold-out", "jaw", "--muscles", "cheek_l_lift"]) == 0
    text = capsys.readouterr().out
    assert "smile_l" in text and "(held out)" in text
    tuned = load_rig(out)
    assert tuned.muscle("cheek_l_lift").radius > rig.muscle("cheek_l_lift").radius
    assert fba(["face", "fit", paths[0], "--face", str(out), "--json"]) == 0  # the rig finds its face
    assert fba(["face", "tune", paths[0], "--out", str(out), "--hold-out", "smile_l"]) == 1
    assert "leaves no target" in capsys.readouterr().err
    assert fba(["face", "tune", paths[0], "--out", str(out), "--muscles", "cheek_q"]) == 1
    assert "no muscle named 'cheek_q'" in capsys.readouterr().err
