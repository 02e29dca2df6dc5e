"""Fitting FAPs to a target shape (muscles.fidelity.fit) and `fba face fit`, on the built-in face: targets made
with known FAPs come back with their FAPs and a residual of ~0; noise degrades the residual gracefully."""

from __future__ import annotations

import json

import numpy as np
import pytest

from codec.faps import fap
from muscles.cli.face import mesh_bytes, parse_fap_assignment
from muscles.cli.main import main as fba
from muscles.deform import Deformer
from muscles.fidelity.fit import FitError, Fitter, align_to_face, load_target, read_obj_vertices, skin_mask
from muscles.rig_build import load_face_and_rig

#: what a refit of a pose the rig made comes to: the refinement stops after 25 evaluations (1.0e-4 for KNOWN,
#: its FAPs within 0.02 FAPU, since the jaw's share reaches 1 a radius inside its border)
EXACT = 2e-4
KNOWN = {"open_jaw": 300, "raise_l_cornerlip": 200, "stretch_l_cornerlip": 100, "close_t_l_eyelid": 500,
         "raise_l_i_eyebrow": 150}  # fmt: skip  (one-sided on purpose: left and right FAPs are independent)


def _vector(values: dict) -> np.ndarray:
    x = np.zeros(68)
    for k, v in values.items():
        x[fap(k).number - 1] = v
    return x


@pytest.fixture(scope="module")
def rigged():
    face, rig = load_face_and_rig()
    d = Deformer(face, rig)
    return face, rig, d, Fitter(d)


def _write_obj(path, face, points) -> None:
    path.write_bytes(mesh_bytes(points, face.triangles, face.colors, "obj"))


def test_known_faps_are_recovered_with_zero_residual(rigged):
    face, rig, d, fitter = rigged
    target = d.deform(_vector(KNOWN))
    res = fitter.fit(target)
    assert res.relative < EXACT and res.rms_mm < 1e-3
    for name, value in KNOWN.items():
        assert res.faps[fap(name).number - 1] == pytest.approx(value, abs=0.5), name
    # the right side stays still: a one-sided shape gives one-sided FAPs
    for name in ("raise_r_cornerlip", "close_t_r_eyelid", "raise_r_i_eyebrow"):
        assert abs(res.faps[fap(name).number - 1]) < 0.5, name
    assert res.moved.sum() > 0 and not res.moved[~skin_mask(rig)].any()


def test_noise_degrades_the_residual_gracefully(rigged):
    face, rig, d, fitter = rigged
    clean = d.deform(_vector(KNOWN))
    rng = np.random.default_rng(1)
    rel, err_jaw = [], []
    for sigma in (0.0, 0.02, 0.1, 0.3):
        res = fitter.fit(clean + rng.normal(0.0, sigma, clean.shape))
        rel.append(res.relative)
        err_jaw.append(abs(res.faps[fap("open_jaw").number - 1] - KNOWN["open_jaw"]))
    assert rel == sorted(rel) and rel[-1] < 0.5
    assert max(err_jaw) < 0.1 * KNOWN["open_jaw"]


def test_the_fit_is_bounded_by_the_fap_ranges(rigged):
    face, rig, d, fitter = rigged
    # pushing the jaw up (a negative open_jaw, which the FAP is not allowed) fits as 0, not as a negative value
    target = 2 * d.points0 - d.deform(_vector({"open_jaw": 300}))  # the jaw's motion reversed
    res = fitter.fit(target)
    assert res.faps[fap("open_jaw").number - 1] >= 0.0
    assert res.relative > 0.05


def test_a_jaw_that_opens_and_goes_back_fits_a_negative_thrust(rigged):
    """thrust_jaw is unidirectional in the FAP table (0..600) but a decoder accepts ±600 and a real jaw goes
    back as it opens: the fit's range for it is ±600 (`Fap.accepted_range`), so a jaw pulled back comes back as such."""
    face, rig, d, fitter = rigged
    assert fap("thrust_jaw").accepted_range == (-600, 600)
    assert fap("open_jaw").accepted_range == (0, fap("open_jaw").max_value)
    want = {"open_jaw": 300, "thrust_jaw": -200}
    res = fitter.fit(d.deform(_vector(want)))
    assert res.faps[fap("thrust_jaw").number - 1] == pytest.approx(-200, abs=2)
    assert res.relative < 1e-3


def test_a_target_only_a_folded_face_would_match_fits_a_pose_that_holds_together(rigged):
    """The closest pose may be a torn face (ICT-FaceKit's jawOpen: 67 triangles folded): the fit holds back the
    FAPs that fold it and refits the others. A corner raised far past where this face folds is fitted by a
    lower, clean raise, still much closer than the neutral face; without the guard the fit is the torn pose."""
    from muscles.faces.check import FaceChecker  # noqa: PLC0415

    face, rig, d, fitter = rigged
    ck = FaceChecker(d)
    n = fap("raise_l_cornerlip").number
    lo, hi = rig.fold_free[n]
    far = min(2.0 * hi, fap("raise_l_cornerlip").accepted_range[1])  # a value the FAP's range still has
    target = d.deform(_vector({"raise_l_cornerlip": far}))
    assert not ck.defects(target).fold_free
    torn = Fitter(d, hold_together=False).fit(target)
    assert torn.relative < 1e-3 and not ck.defects(torn.points).fold_free
    res = fitter.fit(target)
    assert ck.defects(res.points).fold_free and ck.fold_depth(res.points) == 0.0
    assert res.faps[n - 1] < far and res.relative < 0.8 and "raise_l_cornerlip" in res.held
    clean = d.deform(_vector(KNOWN))  # a pose that holds is fitted as before, exactly
    assert fitter.fit(clean).relative < EXACT


def test_a_held_fap_is_let_out_again_as_far_as_the_face_holds(rigged, monkeypatch):
    """Each round holds its culprit at `PULL_BACK` of its value, a coarse step: a corner raised to the end of
    its range, well past where the face folds, was held at 768 (inner and outer), though the refit holds with
    more. The release lets each held FAP out again, all the way or by half a step, where the face still holds
    and fits better (ICT-FaceKit's jawOpen: thrust_jaw held at −480 holds further back, 0.457 → 0.401). Here the
    inner corner comes out to 864 (0.356 → 0.347; both corners did, 0.03 better, before the corners reached
    further out, `deform.CORNER_REACH_OUT`)."""
    from muscles.faces.check import FaceChecker  # noqa: PLC0415

    face, rig, d, fitter = rigged
    n, no = fap("raise_l_cornerlip").number, fap("raise_l_cornerlip_o").number
    far = fap("raise_l_cornerlip").accepted_range[1]
    assert far > 1.25 * rig.fold_free[n][1]
    target = d.deform(_vector({"raise_l_cornerlip": far}))
    res = fitter.fit(target)
    monkeypatch.setattr(Fitter, "_release", lambda self, x, *a, **k: x)
    held = fitter.fit(target)
    ck = FaceChecker(d)
    assert ck.defects(res.points).fold_free and ck.defects(held.points).fold_free
    assert {n, no} <= set(held.limits) and res.relative < held.relative - 0.005
    out = [k for k in (n, no) if res.faps[k - 1] > held.faps[k - 1] + 50]
    assert out, (res.faps[n - 1], res.faps[no - 1], held.faps[n - 1], held.faps[no - 1])
    for k in (n, no):
        assert res.faps[k - 1] >= held.faps[k - 1] - 1e-6 and res.faps[k - 1] <= res.limits[k][1] + 1e-6


def test_a_pose_that_will_not_unfold_in_its_rounds_is_scaled_towards_neutral_until_it_holds(rigged, monkeypatch):
    from muscles.faces.check import FaceChecker  # noqa: PLC0415
    from muscles.fidelity import fit as fit_mod  # noqa: PLC0415

    face, rig, d, fitter = rigged
    n = fap("raise_l_cornerlip").number
    target = d.deform(_vector({"raise_l_cornerlip": 2.0 * rig.fold_free[n][1], "open_jaw": 300}))
    monkeypatch.setattr(fit_mod, "MAX_ROUNDS", 0)
    res = fitter.fit(target)
    assert FaceChecker(d).defects(res.points).fold_free
    assert res.held and res.held[-1].startswith("every FAP (× ")
    assert 0.3 < res.faps[n - 1] / (2.0 * rig.fold_free[n][1]) < 1
    # the limits a tuner's linear fits keep to record the scaling: each FAP between 0 and where it ended
    moved = {k + 1 for k in np.nonzero(res.faps)[0] if k >= 2}
    assert moved and moved <= set(res.limits)
    for k in moved:
        lo, hi = res.limits[k]
        assert lo <= res.faps[k - 1] <= hi and 0.0 in (lo, hi)


class _Stop(Exception):
    pass


def test_an_unfolding_fit_reports_every_round_and_trial_and_a_raise_ends_it_leaving_nothing(rigged):
    """Unfolding takes seconds (15–30 s for the ICT head's jawOpen): the fit reports each round and each FAP it
    tries holding back, so a display can follow it and cancel it (the callback raises); the next fit of the same
    Fitter is the uninterrupted one."""
    face, rig, d, _ = rigged
    fitter = Fitter(d, refine=False)  # the unfolding alone (the refinement is reported apart, below)
    n = fap("raise_l_cornerlip").number
    far = min(2.0 * rig.fold_free[n][1], fap("raise_l_cornerlip").accepted_range[1])  # as above
    target = d.deform(_vector({"raise_l_cornerlip": far}))
    seen = []
    res = fitter.fit(target, progress=seen.append)
    assert res.held and seen[0].stage == "fitting"
    rounds = sorted({p.round for p in seen if p.round})
    assert rounds == list(range(1, len(rounds) + 1)) and len(rounds) >= len(res.held)
    for r in rounds:
        steps = [p for p in seen if p.round == r]
        assert steps[0].stage == "unfolding" and steps[0].folded + steps[0].lids > 0
        trials = [p for p in steps if p.stage == "trying"]
        assert [p.step for p in trials] == list(range(1, trials[0].steps + 1)) and trials[0].steps > 1
        assert set(steps[0].held) <= set(res.held)
    trial = next(p for p in seen if p.stage == "trying" and p.round == rounds[-1])
    text = str(trial)
    assert f"round {rounds[-1]} of at most" in text and f"trying {trial.fap} held back (1 of {trial.steps})" in text
    assert "skin triangle" in text and (len(rounds) == 1 or "held back: " in text)

    def stop(p) -> None:
        calls.append(p)
        if len(calls) == len(seen) // 2:
            raise _Stop

    calls = []
    with pytest.raises(_Stop):
        fitter.fit(target, progress=stop)
    again = fitter.fit(target)
    assert np.array_equal(again.faps, res.faps) and again.held == res.held


def test_the_refinement_reports_each_evaluation_and_stops_when_told(rigged):
    face, rig, d, fitter = rigged
    target = d.deform(_vector(KNOWN))  # a lid: the refinement runs on the full deformation
    seen = []
    res = fitter.fit(target, progress=seen.append)
    refining = [p.step for p in seen if p.stage == "refining"]
    assert len(refining) > 3 and refining == list(range(1, len(refining) + 1))
    assert "refining on the full deformation (evaluation 1)" in str(seen[1])

    def stop(p) -> None:
        if p.stage == "refining" and p.step == 3:
            raise _Stop

    with pytest.raises(_Stop):
        fitter.fit(target, progress=stop)
    assert np.array_equal(fitter.fit(target).faps, res.faps)


def test_neutral_target_is_refused(rigged):
    face, rig, d, fitter = rigged
    with pytest.raises(FitError, match="does not move the skin"):
        fitter.fit(d.points0.copy())


def test_obj_vertices_in_file_order_and_bad_lines(tmp_path):
    p = tmp_path / "t.obj"
    p.write_text("# c\nv 1 2 3\nvt 0.5 0.5\nv 4 5 6\nf 1 2 1\nv 7 8 9\n")
    assert read_obj_vertices(p).tolist() == [[1, 2, 3], [4, 5, 6], [7, 8, 9]]
    p.write_text("v 1 2 3\nv 1 x 3\n")
    with pytest.raises(FitError, match=r"t\.obj:2: "):
        read_obj_vertices(p)


def test_target_in_cm_and_offset_is_aligned(rigged):
    face, rig, d, fitter = rigged
    target = d.deform(_vector(KNOWN))
    aligned, scale = align_to_face((target + [1.0, -2.0, 3.0]) / 10.0, d.points0)
    assert scale == 10.0
    assert fitter.fit(aligned).relative < 1e-3


def test_cli_fit_prints_faps_ready_for_pose_and_json(rigged, tmp_path, capsys):
    face, rig, d, fitter = rigged
    obj = tmp_path / "target.obj"
    _write_obj(obj, face, d.deform(_vector(KNOWN)))
    assert fba(["face", "fit", str(obj)]) == 0
    lines = capsys.readouterr().out.splitlines()
    values = dict(parse_fap_assignment(x) for x in lines if not x.startswith("#"))
    assert values[fap("open_jaw").number] == pytest.approx(300, abs=0.5)
    assert "relative 0.000" in lines[-1]
    assert fba(["face", "fit", str(obj), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"faps", "rms_mm", "relative", "held_back"} and data["held_back"] == []
    assert data["faps"]["close_t_l_eyelid"] == pytest.approx(500, abs=0.5) and data["relative"] < 1e-3


def test_cli_fit_wrong_vertex_count_is_one_line(rigged, tmp_path, capsys):
    face, rig, d, fitter = rigged
    obj = tmp_path / "small.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    assert fba(["face", "fit", str(obj)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "small.obj: 3 vertices" in err[0] and str(face.n_vertices) in err[0]


def test_load_target_checks_the_count(rigged, tmp_path):
    face, rig, d, fitter = rigged
    obj = tmp_path / "t.obj"
    _write_obj(obj, face, d.points0)
    assert load_target(obj, face).shape == (face.n_vertices, 3)


def test_the_refinement_runs_on_one_blas_thread(rigged, monkeypatch):
    """OpenBLAS's threads made the refinement's many small products 9× slower on two busy cores (ICT jawOpen:
    172 s against 19 s): the refinement runs on `REFINE_BLAS_THREADS`, and the caller's setting is back after."""
    from threadpoolctl import threadpool_info  # noqa: PLC0415

    from muscles.fidelity import fit as fit_mod  # noqa: PLC0415

    def blas_threads() -> list[int]:
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    seen: list[list[int]] = []
    real = fit_mod.least_squares
    monkeypatch.setattr(fit_mod, "least_squares", lambda *a, **k: (seen.append(blas_threads()), real(*a, **k))[1])
    before = blas_threads()
    face, rig, d, fitter = rigged
    fitter.fit(d.deform(_vector(KNOWN)))  # the lid's closing is non-linear: the fit refines
    assert seen and all(n == [fit_mod.REFINE_BLAS_THREADS] * len(n) for n in seen)
    assert blas_threads() == before


def test_a_held_back_fit_gives_its_limits_and_a_linear_fit_keeps_to_them(rigged):
    """What the guard held back is part of the result (`FitResult.limits`, FAPU): the tuner's linear fits keep to
    it, so that its search does not grow muscles for motion the full fit cannot use without folding the face."""
    face, rig, d, fitter = rigged
    n = fap("raise_l_cornerlip").number
    far = fap("raise_l_cornerlip").accepted_range[1]
    target = d.deform(_vector({"raise_l_cornerlip": far}))
    res = fitter.fit(target)
    lo, hi = res.limits[n]
    assert hi < far and res.faps[n - 1] <= hi + 1e-6
    free, kept = fitter.relative_linear(target), fitter.relative_linear(target, limits=res.limits)
    assert kept > 3 * free  # within the limits, the linear fit cannot raise the corner as far
    assert fitter.fit(d.deform(_vector(KNOWN))).limits == {}  # a pose that holds: nothing held back
