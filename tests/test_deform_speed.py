"""The deformer's fast paths (issue 12's 1 ms frame) compute what their first formulations did: slow
references of those live here, not in the product, and every frame below must match them within 1e-6 mm on
both faces. The lid slide (both eyes in one compiled pass, was one eye at a time in numpy), the eyes' turn, the
head's turn with its neck (was scipy's Rotation and np.cross), the lips' contact (was a k-d tree and np.interp)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from codec.faps import FAPS
from muscles.deform import HEAD_FAPS, Deformer
from muscles.lids import CARRY_SLOPE, CHORD_CLEARANCE, KEEP_OFF, EyeSurface, LidSlide
from muscles.model import _REACH, _SIN_COS, axis_angle, head_rotation, sin_versine, turn_rows
from tests.test_lids import SAMPLE, _faces, _vec, face_deformer

TOLERANCE = 1e-6  # mm


@pytest.fixture(scope="module", params=list(_faces()))
def deformer(request):
    return face_deformer(request)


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
    """One eye's slide as first written: a padded neighbour table for the sag, three look-ups per frame; then
    the push carried to the neighbours (issue 13), vertex by vertex."""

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
        new = rel.copy()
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
            new[i] = r
        # a pushed vertex carries its neighbours: each pushed at least as far as any other less CARRY_SLOPE × their
        # rest distance (to the fixed point), along its own way out (in depth in front, else along the ray)
        own = np.linalg.norm(new - rel, axis=1)
        push = own.copy()
        changed = True
        while changed:
            changed = False
            for i, (n, lens) in enumerate(zip(self.nbr, self.len0)):
                for j, length in zip(n, lens):
                    if push[j] - CARRY_SLOPE * length > push[i]:
                        push[i], changed = push[j] - CARRY_SLOPE * length, True
        for i in np.nonzero(push > own + 1e-9)[0]:
            q = new[i]
            m = np.linalg.norm(q)
            new[i] = q + (push[i] - own[i]) * (np.array([0.0, 0.0, 1.0]) if q[2] > 0.5 * m else q / max(m, 1e-12))
        pts[self.ids] = pivot + new


class _ReferenceSlides:
    """Standing in for the deformer's `LidSlides`: each eye in turn, turned, then its lids slid (as the deformer
    did it)."""

    def __init__(self, d: Deformer) -> None:
        self.slides = {k: _ReferenceSlide(d.points0, e["slide"], d.face.triangles) for k, e in d._eyes.items()}
        self.eyes = {k: e["ids"] for k, e in d._eyes.items()}
        self.calls = 0

    def apply(self, pts, moves) -> None:
        for key, (pivot, rot) in moves.items():
            if rot is not None:
                ids = self.eyes[key]
                pts[ids] = pivot + np.einsum("nj,ij->ni", pts[ids] - pivot, rot)
            self.slides[key].apply(pts, pivot, rot)
            self.calls += 1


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
    for _ in range(3):  # everything anywhere in its range: lids past closed over eyes turned far (the kernels' edges)
        v = np.zeros(68)
        for f in FAPS[2:]:
            v[f.index] = rng.uniform(f.min_value, f.max_value)
        out.append(v)
    return out


def test_the_eyes_lids_are_apart_so_both_eyes_slide_in_one_pass(deformer):
    assert deformer._slides.joint  # else each eye's lids slide right after it turns, one eye at a time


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


def _reference_head(d: Deformer, pts: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The head's turn as first written: every vertex about 7.1, then the neck by its share of the angle."""
    R = head_rotation(*(f[n - 1] * d.unit[n - 1] for n in HEAD_FAPS))
    h = d._head
    c, rest = h["pivot"], h["rest"]
    before = pts[rest] - c
    out = pts @ R.T + (c - R @ c)
    rv = Rotation.from_matrix(R).as_rotvec()
    angle = float(np.linalg.norm(rv))
    k = rv / angle
    t = h["w_rest"] * angle
    cos, sin = np.cos(t)[:, None], np.sin(t)[:, None]
    out[rest] = c + before * cos + np.cross(k, before) * sin + np.outer(before @ k, k) * (1 - cos)
    return out


def test_the_head_turn_matches_the_reference(deformer):
    d = deformer
    assert d._head is not None and len(d._head["rest"]) > 100  # a neck that fades
    for pitch, yaw, roll in ((12000, 0, 0), (0, -30000, 0), (0, 0, 9000), (12000, 12000, 12000), (-40000, 25000, 3),
                             (2, 0, 0)):  # fmt: skip
        f = _vec(close_t_l_eyelid=500, yaw_l_eyeball=20000, open_jaw=300)
        f[[n - 1 for n in HEAD_FAPS]] = pitch, yaw, roll
        want = _reference_head(d, d.deform(f, head=False), f)
        got = d.deform(f)
        assert np.abs(got - want).max() <= TOLERANCE
        assert np.abs(got - d.deform(f, head=False)).max() > 1e-4  # the head did turn
        out = np.zeros((d.n, 3), order="F")  # a caller's array, even a strided one, gets the same frame
        assert d.deform(f, out=out) is out and np.abs(out - got).max() == 0.0


def test_axis_angle_matches_scipy_from_no_turn_to_half_a_turn():
    rng = np.random.default_rng(7)
    angles = np.concatenate([rng.uniform(0, np.pi, 190), [0, 1e-9, 1e-7, 1e-5, 0.5, np.pi - 1e-7, np.pi, 2, 3]])
    axes = rng.normal(size=(len(angles), 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    for axis, angle in zip(axes, angles):
        R = Rotation.from_rotvec(axis * angle).as_matrix()
        k, a = axis_angle(R)
        assert np.abs(k * a - Rotation.from_matrix(R).as_rotvec()).max() < 1e-9
        assert abs(np.linalg.norm(k) - 1.0) < 1e-12


def test_head_rotation_is_yaw_then_pitch_then_roll():
    turns = ((0.3, 0, 0), (0, -0.5, 0), (0, 0, 0.2), (0.12, 0.12, 0.12), (-0.4, 0.25, 3e-5), (2.0, -3.0, 1.0))
    for pitch, yaw, roll in turns:
        want = Rotation.from_euler("YXZ", [yaw, pitch, roll]).as_matrix()  # intrinsic: R_y · R_x · R_z
        assert np.abs(head_rotation(pitch, yaw, roll) - want).max() < 1e-15


@pytest.mark.parametrize("largest", [0.0, 1e-9, 0.01, 0.12, 0.5, 1.0, 2.0, np.pi])
def test_sin_versine_matches_numpy_up_to_a_half_turn(largest):
    terms = next((n for n, r in enumerate(_REACH, 1) if largest / 2 <= r), len(_SIN_COS))  # as turn_rows picks
    t = np.concatenate([np.linspace(-largest, largest, 2001), [largest, -largest, 0.0]])
    s, v = np.array([sin_versine(x, terms) for x in t]).T
    assert np.abs(s - np.sin(t)).max() <= 1e-15
    assert np.abs(v - (1.0 - np.cos(t))).max() <= 1e-15


def test_turn_rows_turns_about_the_point():
    rng = np.random.default_rng(4)
    pts = rng.normal(size=(1000, 3)) * 30
    rot = Rotation.from_rotvec([0.3, -0.2, 0.1]).as_matrix()
    about = np.array([3.0, 40.0, -5.0])
    want = about + (pts - about) @ rot.T
    for got, ref in ((pts.copy(), want), (np.asfortranarray(pts), want), (pts.copy()[::2], want[::2])):
        turn_rows(got, rot, about)  # in place, also on a strided array
        assert np.abs(got - ref).max() < 1e-12


def test_turn_rows_fades_the_rows_it_is_told_by_their_share():
    """The neck's rows turn by their share of the angle about the same axis; share 1 is the whole turn, 0 none."""
    rng = np.random.default_rng(8)
    pts = rng.normal(size=(500, 3)) * 30
    rv = np.array([0.4, -0.3, 0.2])
    rot, about = Rotation.from_rotvec(rv).as_matrix(), np.array([1.0, -60.0, 4.0])
    ids = np.sort(rng.choice(500, size=120, replace=False))
    share = rng.uniform(0, 1, size=120)
    share[:3] = 0.0, 1.0, 0.5
    got = pts.copy()
    turn_rows(got, rot, about, (ids, share, *axis_angle(rot)))
    want = about + (pts - about) @ rot.T
    want[ids] = [about + Rotation.from_rotvec(rv * w).apply(p - about) for p, w in zip(pts[ids], share)]
    assert np.abs(got - want).max() < 1e-12
    assert np.array_equal(got[ids[0]], pts[ids[0]])  # share 0: untouched


def test_the_jaws_frame_coefficients_are_its_transform(deformer):
    jaw = deformer._jaw
    assert jaw is not None
    for drop in (0.0, 0.3, 4.0, 17.0, -2.0):
        R, t = jaw.transform(drop)
        want = np.array([R[1, 1] - 1.0, R[2, 1], t[1], t[2]]) if drop else np.zeros(4)
        assert np.abs(jaw.coefficients(drop) - want).max() <= 1e-12


def test_the_lips_give_by_maps_matches_np_interp(deformer, monkeypatch):
    """`LipContact.apply` spreads each lip's give by maps built once per face (`_give`); spelt out with np.interp
    (`give_by_interp`) it moves every vertex the same, within 1e-9 mm, also where the ICT head's lower rim runs
    past the corners (its knots fold back)."""
    d = deformer
    lips = d._lips
    assert lips._give(d.points0) is not None
    monkeypatch.setattr(d, "lip_contact", False)  # the frames as the contact rule gets them
    pressing = [_vec(raise_b_midlip=500, lower_t_midlip=250, raise_b_lip_lm=400, raise_b_lip_rm=400),
                _vec(raise_b_midlip=300, stretch_l_cornerlip=200, lower_t_lip_lm=150), *_frames()[-4:]]  # fmt: skip
    pressed = 0
    for v in pressing:
        pts = d.deform(v, head=False)
        o = lips.overlap(pts)
        pressed += o.max() > 0.5
        fast, slow = pts.copy(), pts.copy()
        lips.apply(fast, d.points0)
        lips.give_by_interp(slow, d.points0, o)
        assert np.abs(fast - slow).max() <= 1e-9
        strided = np.asfortranarray(pts)  # a caller's strided array gets the same
        assert np.array_equal(lips.overlap(strided), o)
        lips.apply(strided, d.points0)
        assert np.abs(strided - fast).max() == 0.0
    assert pressed >= 2  # the lips did press (else the comparison proves nothing)


def test_riders_follow_their_anchors_as_the_weighted_sum_says(deformer):
    """A rider (the ICT lashes) moves by the weighted displacement of its seam anchors; the flat product
    (`Riders.apply`: one vector, the lashes' ids one run) gives that, on a contiguous or a strided array."""
    r = deformer._riders
    if not r:
        pytest.skip("this face has no riders")
    p0 = deformer.points0
    pts = p0 + np.random.default_rng(9).normal(size=p0.shape)
    want = pts.copy()
    want[r.riders] = p0[r.riders] + np.einsum("nk,nkj->nj", r.weights, pts[r.anchors] - p0[r.anchors])
    for got in (pts.copy(), np.asfortranarray(pts)):
        r.apply(got)
        assert np.abs(got - want).max() <= 1e-12


# ------------------------------------------------------------------------------- lip contact (compiled)
def _reference_overlap(lips, pts: np.ndarray) -> np.ndarray:
    """`LipContact.overlap` as first written in numpy: a k-d tree of the facing upper vertices in (x, z),
    np.interp over the upper rim and the 0.5-mm bins' lowest heights, np.searchsorted for each facing lower
    vertex's rim vertex."""
    from scipy.spatial import cKDTree

    xu = pts[lips.up_rim, 0]
    order = np.argsort(xu)
    above = pts[lips.lo_rim, 1] - np.interp(pts[lips.lo_rim, 0], xu[order], pts[lips.up_rim, 1][order])
    if lips.kind != "paths":
        above = np.maximum(above, pts[lips.lo_rim, 1] - pts[lips.up_rim, 1])
    o = np.maximum(0.0, above - lips.gap0)
    if lips.faces is not None:
        up, lo, keep, keep_env = lips.faces
        y_lo, y_up = pts[lo, 1], pts[up, 1]
        if y_lo.max() + max(keep.max(), keep_env.max()) > y_up.min():
            dist, k = cKDTree(pts[up][:, [0, 2]]).query(pts[lo][:, [0, 2]], k=3, distance_upper_bound=1.5)
            w = np.where(np.isfinite(dist), 1.0 / (dist + 0.05), 0.0)
            k = np.minimum(k, len(up) - 1)
            total = w.sum(axis=1)
            cross = np.where(total > 0, y_lo - (w * y_up[k]).sum(axis=1) / np.maximum(total, 1e-12) + keep, 0.0)
            b = np.floor(pts[up, 0] / 0.5).astype(np.int64)
            low = np.full(b.max() - b.min() + 1, np.inf)
            np.minimum.at(low, b - b.min(), y_up)
            middle = (np.arange(len(low)) + 0.5) * 0.5 + b.min() * 0.5
            ok = np.isfinite(low)
            cross = np.maximum(cross, y_lo - np.interp(pts[lo, 0], middle[ok], low[ok]) + keep_env)
            knots = pts[lips.lo_rim, 0]
            i = np.clip(np.searchsorted(knots, pts[lo, 0]), 1, len(knots) - 1)
            rim = np.where(np.abs(knots[i - 1] - pts[lo, 0]) <= np.abs(knots[i] - pts[lo, 0]), i - 1, i)
            area = np.zeros(len(o))
            np.maximum.at(area, rim, cross)
            o = np.maximum(o, area)
    o[lips.at_corner] = 0.0
    return o


def test_the_compiled_lip_contact_matches_the_numpy_rule(deformer, monkeypatch):
    """The contact rule's kernels (`muscles.lips._resolve`) against the rule in numpy (`_reference_overlap`, the
    give by np.interp): the same overlap within 1e-9 mm and the same resolved frame, on pressed lips, on the
    library's visemes and expressions, and on frames extreme enough to fold the ICT lower rim back on itself
    (where np.searchsorted's guess decides which rim vertex a lower vertex reads)."""
    from muscles.resolve import default_library

    d, lips = deformer, deformer._lips
    lib = default_library()
    rng = np.random.default_rng(31)
    frames = [*_frames(), *(lib.viseme(v) for v in range(1, 15)), *(lib.expression(e) for e in range(1, 7))]
    for i in range(16):  # every lip FAP at once, to and past its range; every FAP anywhere in its range
        v = np.zeros(68)
        for f in FAPS[2:]:
            if i % 2:
                v[f.index] = rng.uniform(f.min_value, f.max_value)
            elif "lip" in f.name or f.name in ("open_jaw", "thrust_jaw", "shift_jaw"):
                v[f.index] = rng.uniform(-1.5, 1.5) * f.max_value
        frames.append(v)
    monkeypatch.setattr(d, "lip_contact", False)
    pressed = folded = 0
    for v in frames:
        pts = d.deform(v, head=False)
        want_o = _reference_overlap(lips, pts)
        assert np.abs(lips.overlap(pts) - want_o).max(initial=0.0) <= 1e-9
        pressed += want_o.max(initial=0.0) > 0.5
        folded += bool((np.diff(pts[lips.lo_rim, 0]) < 0).any())
        want, got = pts.copy(), pts.copy()
        for _ in range(3):  # `resolve` spelt out: passes until the overlap is below 0.02 mm
            o = _reference_overlap(lips, want)
            if o.max(initial=0.0) <= 1e-9:
                break
            lips.give_by_interp(want, d.points0, o)
            if o.max() <= 0.02:
                break
        lips.resolve(got, d.points0)
        assert np.abs(got - want).max() <= 1e-9
    assert pressed >= 10
    assert folded >= (3 if lips.faces is not None else 0)  # the ICT rim does fold on some


def test_a_kernel_compiles_where_numba_has_no_cache_folder():
    """`model.kernel` is numba's njit with its cache, or without where no cache folder is writable (a read-only
    install, no writable home): numba then refuses ``cache=True`` outright, and the deformer would not import."""
    from numba import njit

    from muscles.model import kernel

    ns: dict = {}
    exec("def f(x):\n    return x + 1\n", ns)  # no source file: numba has no cache folder for it
    with pytest.raises(RuntimeError, match="no locator"):
        njit(cache=True)(ns["f"])
    assert kernel(ns["f"])(2) == 3
    assert kernel(inline="always")(ns["f"])(4.5) == 5.5
