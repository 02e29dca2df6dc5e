"""The lid slide's fast pass (both eyes in one run of numpy calls, issue 12's 1 ms frame) computes what the
slide computed before it, one eye at a time: a slow reference of that formulation lives here, not in the
product, and every frame below must match it within 1e-6 mm on both faces."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codec.faps import FAPS, fap
from muscles.deform import Deformer
from muscles.lids import CHORD_CLEARANCE, KEEP_OFF, EyeSurface, LidSlide
from muscles.rig_build import load_face_and_rig

ROOT = Path(__file__).resolve().parents[1]
KIT = ROOT.parent / "shared" / "fixtures" / "ict-facekit"
SAMPLE = ROOT / "assets" / "samples" / "blinks_head.fap"
TOLERANCE = 1e-6  # mm


def _faces():
    yield pytest.param(None, id="built-in")
    if (KIT / "generic_neutral_mesh.obj").is_file():
        yield pytest.param("ict-facekit", id="ict-facekit")
    else:
        yield pytest.param("ict-facekit", id="ict-facekit", marks=pytest.mark.skip(reason=f"no ICT kit at {KIT}"))


@pytest.fixture(scope="module", params=list(_faces()))
def deformer(request):
    if request.param:
        mp = pytest.MonkeyPatch()
        mp.setenv("FBA_STUDIO_DATA", str(KIT))
        request.addfinalizer(mp.undo)
    return Deformer(*load_face_and_rig(request.param))


# ------------------------------------------------------------------------------- the reference (slow, old)
def _reference_radius(surface: EyeSurface, rel: np.ndarray) -> np.ndarray:
    """The polar/azimuth grid read bilinearly, with the trigonometry and the wrap spelt out."""
    if surface.constant is not None:
        return np.full(len(rel), surface.constant)
    g = surface.grid
    nt, nph = g.shape
    r = np.maximum(np.linalg.norm(rel, axis=1), 1e-12)
    t = np.clip(np.arccos(np.clip(rel[:, 2] / r, -1.0, 1.0)) * (nt / np.pi) - 0.5, 0.0, nt - 1.0)
    p = (np.arctan2(rel[:, 1], rel[:, 0]) + np.pi) * (nph / (2 * np.pi)) - 0.5
    i0 = np.minimum(t.astype(np.int64), nt - 2)
    ft = t - i0
    j0 = np.floor(p).astype(np.int64)
    fp = p - j0
    j0 %= nph
    j1 = (j0 + 1) % nph
    top = g[i0, j0] * (1 - fp) + g[i0, j1] * fp
    bottom = g[i0 + 1, j0] * (1 - fp) + g[i0 + 1, j1] * fp
    return top * (1 - ft) + bottom * ft


class _ReferenceSlide:
    """One eye's slide as first written: a padded neighbour table for the sag, three look-ups per frame."""

    def __init__(self, points0, slide: LidSlide, triangles) -> None:
        self.pivot, self.ids, self.surface = slide.pivot, slide.ids, slide.surface
        rel0 = points0[self.ids] - self.pivot
        rest = np.linalg.norm(rel0, axis=1) - _reference_radius(self.surface, rel0)
        self.clear = np.minimum(rest, KEEP_OFF * self.surface.front)
        local = np.full(len(points0), -1, dtype=np.int64)
        local[self.ids] = np.arange(len(self.ids))
        t = local[np.asarray(triangles)]
        e = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        e = np.unique(np.sort(e[(e >= 0).all(axis=1)], axis=1), axis=0)
        self.nbr = [[] for _ in self.ids]
        for a, b in e:
            self.nbr[a].append(b)
            self.nbr[b].append(a)
        self.len0 = [np.linalg.norm(rel0[n] - rel0[i], axis=1) for i, n in enumerate(self.nbr)]

    def apply(self, pts, pivot, rot) -> None:
        rel = pts[self.ids] - pivot
        front = self.surface.front
        sag = np.array([max([0.0, *(np.sum((rel[n] - rel[i]) ** 2, axis=1) - self.len0[i] ** 2)])
                        for i, n in enumerate(self.nbr)])  # fmt: skip
        clear = np.maximum(self.clear, np.minimum(self.clear, CHORD_CLEARANCE * front) + sag / (8 * front))
        for i in range(len(self.ids)):
            r, c = rel[i].copy(), clear[i]
            if np.linalg.norm(r) >= self.surface.largest + c:
                continue
            if np.linalg.norm(r) >= _reference_radius(self.surface, (r if rot is None else r @ rot)[None])[0] + c:
                continue
            for _ in range(2):
                t = _reference_radius(self.surface, (r if rot is None else r @ rot)[None])[0] + c
                m = np.linalg.norm(r)
                if m >= t:
                    continue
                rad = t**2 - r[0] ** 2 - r[1] ** 2
                if r[2] > 0.5 * m and rad > 0:
                    r[2] = np.sqrt(rad)
                else:
                    r *= t / max(m, 1e-12)
            pts[self.ids[i]] = pivot + r


class _ReferenceSlides:
    """Each eye's reference slide in turn, standing in for the deformer's `LidSlides`."""

    def __init__(self, d: Deformer) -> None:
        self.slides = {k: _ReferenceSlide(d.points0, e["slide"], d.face.triangles) for k, e in d._eyes.items()}
        self.joint = d._slides.joint
        self.calls = 0

    def apply(self, pts, moves) -> None:
        for key, (pivot, rot) in moves.items():
            self.slides[key].apply(pts, pivot, rot)
            self.calls += 1


def _vec(**vals: float) -> np.ndarray:
    f = np.zeros(68)
    for k, v in vals.items():
        f[fap(k).number - 1] = v
    return f


def _frames() -> list[np.ndarray]:
    from codec.files import load_sequence

    both = {"close_t_l_eyelid", "close_t_r_eyelid"}
    out = [_vec(**dict.fromkeys(both, v)) for v in (300, 1024, 1200, -300)]  # opening, closed, past closed
    out += [_vec(close_b_l_eyelid=300, close_b_r_eyelid=300), _vec(close_t_l_eyelid=951, close_b_l_eyelid=114)]
    out += [_vec(yaw_l_eyeball=40000, yaw_r_eyeball=40000, close_t_l_eyelid=300),  # gaze turns
            _vec(pitch_l_eyeball=-30000, pitch_r_eyeball=25000, close_t_l_eyelid=600, close_t_r_eyelid=600),
            _vec(pitch_l_eyeball=25000), _vec(yaw_r_eyeball=-30000, pitch_r_eyeball=20000),
            _vec(thrust_l_eyeball=300, close_b_l_eyelid=100), _vec(raise_l_cornerlip=0, lift_l_cheek=400)]  # fmt: skip
    seq = load_sequence(SAMPLE)  # a blink sequence: every 7th frame, through the closing and the opening
    for row in seq.values[::7]:
        v = np.zeros(68)
        v[2:] = row[2:]
        out.append(v)
    rng = np.random.default_rng(12)
    for _ in range(4):  # a bit of everything
        v = np.zeros(68)
        for f in FAPS[2:]:
            v[f.index] = rng.uniform(0.3, 0.5) * f.max_value * rng.choice([-1, 1])
        out.append(v)
    return out


def test_the_eyes_lids_are_apart_so_sliding_them_together_is_sliding_each(deformer):
    assert deformer._slides.joint  # else the deformer slides each eye's lids as it turns it


@pytest.mark.parametrize("joint", [True, False], ids=["both-eyes-at-once", "one-eye-at-a-time"])
def test_the_fast_lid_pass_matches_the_reference(deformer, joint, monkeypatch):
    d = deformer
    frames = _frames()
    monkeypatch.setattr(d._slides, "joint", joint)
    fast = [d.deform(v) for v in frames]
    ref = _ReferenceSlides(d)
    monkeypatch.setattr(d, "_slides", ref)
    worst = 0.0
    moved = 0
    for v, got in zip(frames, fast):
        want = d.deform(v)
        worst = max(worst, float(np.abs(got - want).max()))
        ids = np.concatenate([s.ids for s in ref.slides.values()])
        moved += int((np.abs(want[ids] - (d.points0 + d.displacement(v))[ids]) > 1e-3).any(axis=1).sum())
    assert ref.calls >= len(frames) // 2  # the reference did slide
    assert moved > 100  # and the slide did move lids (else the comparison proves nothing)
    assert worst <= TOLERANCE


def test_the_surface_look_up_matches_the_reference_across_cells_and_the_wrap():
    rng = np.random.default_rng(5)
    u = rng.normal(size=(6000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    s = EyeSurface(u * (12.0 + 2.0 * np.clip(u[:, 2], 0, None) ** 8 + 0.3 * u[:, 0] * u[:, 1])[:, None])
    q = rng.normal(size=(5000, 3)) * rng.uniform(0.5, 20.0, size=(5000, 1))
    q = np.vstack([q, [[0, 0, 1.0], [0, 0, -3.0], [-1.0, 0, 0], [-1.0, -1e-17, 0], [-1.0, 1e-17, 0], [0, 0, 0]]])
    assert np.abs(s.radius(q) - _reference_radius(s, q)).max() <= 1e-12
