"""Lids over the eyes (issue 13): never in the eyeball, covering the iris when closed, following the gaze."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codec.faps import fap
from muscles.deform import Deformer
from muscles.faces.check import FaceChecker
from muscles.lids import EyeSurface
from muscles.rig_build import load_face_and_rig

SAMPLE = Path(__file__).resolve().parents[1] / "assets" / "samples" / "blinks_head.fap"
KIT = Path(__file__).resolve().parents[1].parent / "shared" / "fixtures" / "ict-facekit"


def _faces():
    yield pytest.param(None, id="built-in")
    if (KIT / "generic_neutral_mesh.obj").is_file():
        yield pytest.param("ict-facekit", id="ict-facekit")
    else:
        yield pytest.param("ict-facekit", id="ict-facekit", marks=pytest.mark.skip(reason=f"no ICT kit at {KIT}"))


def face_deformer(request) -> Deformer:
    """The deformer of the face a `_faces` param names (the ICT head read from the kit's fixture folder);
    tests/test_deform_speed.py shares it."""
    if request.param:
        mp = pytest.MonkeyPatch()
        mp.setenv("FBA_STUDIO_DATA", str(KIT))
        request.addfinalizer(mp.undo)
    return Deformer(*load_face_and_rig(request.param))


@pytest.fixture(scope="module", params=list(_faces()))
def face(request):
    d = face_deformer(request)
    return d, FaceChecker(d)


def _vec(**vals: float) -> np.ndarray:
    f = np.zeros(68)
    for k, v in vals.items():
        f[fap(k).number - 1] = v
    return f


@pytest.mark.parametrize("up, low", [(300, 0), (600, 0), (1024, 0), (1200, 0), (951, 114), (-300, 0), (0, 300),
                                     (0, -200)])  # fmt: skip
def test_lids_never_enter_the_eyeball(face, up, low):
    d, ck = face
    v = _vec(close_t_l_eyelid=up, close_t_r_eyelid=up, close_b_l_eyelid=low, close_b_r_eyelid=low)
    assert ck.lid_penetration(d.deform(v)) == (0, 0.0)  # was 0.4 mm from close_t 600 on the built-in face


def test_lids_stay_out_of_a_turned_or_thrust_eye(face):
    d, ck = face
    for v in (_vec(close_t_l_eyelid=600, pitch_l_eyeball=-30000), _vec(yaw_l_eyeball=40000, close_t_l_eyelid=300),
              _vec(thrust_l_eyeball=300, close_b_l_eyelid=100)):  # fmt: skip
        assert ck.lid_penetration(d.deform(v))[0] == 0


def test_closed_lids_hide_the_iris_in_the_blink_sample(face):
    from codec.files import load_sequence

    d, ck = face
    seq = load_sequence(SAMPLE)
    closed = int(np.argmax(seq.values[:, fap("close_t_l_eyelid").index]))
    v = np.zeros(68)
    v[2:] = seq.values[closed, 2:]
    assert v[fap("close_t_l_eyelid").index] > 900
    assert ck.iris_showing(d.deform(np.zeros(68))) > 100  # open eyes: the check sees the iris
    assert ck.iris_showing(d.deform(v)) == 0  # the iris showed through the closed lids
    assert ck.iris_showing(d.deform(_vec(close_t_l_eyelid=1024, close_t_r_eyelid=1024))) == 0


def test_lids_follow_the_gaze_in_pitch(face):
    d, _ = face
    fp = d.rig.feature_points
    rest = d.points0
    for pitch, sign, most in ((25000, -1, 1.5), (-25000, 1, 0.8)):  # + looks down (about 14°); up saturates sooner
        pts = d.deform(_vec(pitch_l_eyeball=pitch))
        up, low = pts[fp["3.1"], 1] - rest[fp["3.1"], 1], pts[fp["3.3"], 1] - rest[fp["3.3"], 1]
        assert sign * up > most and sign * low > 0.5, (pitch, up, low)  # mm; the lids stood still
        assert abs(pts[fp["3.2"], 1] - rest[fp["3.2"], 1]) < 1e-9  # the other eye's lid does not follow


def test_eye_surface_is_read_by_direction_not_as_a_sphere():
    rng = np.random.default_rng(3)
    u = rng.normal(size=(4000, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = 12.0 + 2.0 * np.clip(u[:, 2], 0, None) ** 8  # a sphere with a cornea's bulge at the front
    s = EyeSurface(u * r[:, None])
    assert s.radius(np.array([[0.0, 0.0, 5.0]]))[0] == pytest.approx(14.0, abs=0.15)
    assert s.radius(np.array([[5.0, 0.0, 0.0]]))[0] == pytest.approx(12.0, abs=0.15)


def _flips(ck, pts) -> int:
    return ck.flipped(pts)[0]


def test_closed_and_blinking_lids_fold_no_skin(face):
    """Issue 13: both lids closed folded 6 triangles at the eye corners of the built-in face (the skin around
    the outer corner wraps back, so columns of the eye's plane lie above one another there) and 62 on the ICT
    head (its lid's back edge and crease, two layers half a millimetre apart)."""
    from codec.files import load_sequence

    d, ck = face
    for t in (512, 1024, 1200):
        assert _flips(ck, d.deform(_vec(close_t_l_eyelid=t, close_t_r_eyelid=t))) == 0, t
    assert _flips(ck, d.deform(_vec(close_b_l_eyelid=300, close_b_r_eyelid=300))) == 0
    seq = load_sequence(SAMPLE)
    v = np.zeros(68)
    for i, row in enumerate(seq.values):
        v[2:] = row[2:]
        assert _flips(ck, d.deform(v)) == 0, f"frame {i} of {SAMPLE.name}"


def test_the_lids_fold_free_range_covers_the_library_and_a_full_closure(face):
    """Was −297..271 (built-in) and −228..137 (ICT) on close_t: short of the library (−280..260) and of closing."""
    from muscles.faces.check import _clean_up_to, library_use

    d, ck = face
    use = library_use()
    for name in ("close_t_l_eyelid", "close_t_r_eyelid", "close_b_l_eyelid", "close_b_r_eyelid"):
        f = fap(name)
        lo, hi = _clean_up_to(d, ck, f.number, f.min_value, 8), _clean_up_to(d, ck, f.number, f.max_value, 8)
        assert lo <= use[f.number][0] and hi >= use[f.number][1], (name, lo, hi)
        if name.startswith("close_t"):
            assert hi >= 1024, (name, hi)


def test_untangle_keeps_a_vertex_from_overtaking_its_neighbour():
    """A column whose top moves 5 mm down and whose foot moves 1 mm: the top passes the foot and the strip
    folds; untangled, the strip keeps its side at either end of the travel, the pinned vertex its weight."""
    from muscles.lids import KEEP_NORMAL, untangle

    pts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 2.0, 0.0],
                    [1.0, 2.0, 0.0]])  # fmt: skip
    tris = np.array([[0, 1, 3], [0, 3, 2], [2, 3, 5], [2, 5, 4]])
    down = np.array([0.0, -1.0, 0.0])
    w = np.array([0.2, 0.2, 0.3, 0.3, 1.0, 1.0])
    idx = np.arange(6)

    def worst(weights, s):
        p = pts + s * weights[:, None] * down
        n0 = np.cross(pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]])
        n = np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]])
        return float((np.einsum("ij,ij->i", n, n0) / np.einsum("ij,ij->i", n0, n0)).min())

    assert worst(w, 5.0) < 0  # folded
    (out,) = untangle([w], idx, pts, tris, down, 5.0, 2.0, np.array([4]), np.ones(6))
    assert worst(out, 5.0) >= KEEP_NORMAL - 0.05 and worst(out, -2.0) >= KEEP_NORMAL - 0.05
    assert out[4] == 1.0 and (out >= 0).all() and (out <= 1).all()


def test_a_vertex_pushed_off_the_eye_carries_the_skin_in_front_of_it():
    """Pushed alone, a vertex in a fold of the lid (the ICT crease: two layers half a millimetre apart) went
    through the layer in front of it; its neighbour is now pushed as far, less their distance (`CARRY_SLOPE`)."""
    from muscles.lids import CARRY_SLOPE, LidSlide, LidSlides

    u = np.random.default_rng(5).normal(size=(3000, 3))
    eye = 10.0 * u / np.linalg.norm(u, axis=1, keepdims=True)
    lid0 = np.array([[0.0, 0.0, 10.6], [0.0, 0.5, 10.8], [0.0, 5.0, 10.4], [1.0, 0.2, 10.7]])
    points0 = np.vstack([eye, lid0])
    ids = np.arange(len(eye), len(points0))
    a, b, far, side = ids
    slide = LidSlides({"eye": LidSlide(points0, np.zeros(3), np.arange(len(eye)), ids,
                                       np.array([[a, b, side], [b, far, side]]))})  # fmt: skip
    pts = points0.copy()
    pts[ids] = [[0.0, -3.0, 9.3], [0.0, -2.5, 10.4], [0.0, 2.0, 10.6], [1.0, -2.8, 10.5]]
    before = pts.copy()
    slide.apply(pts, {"eye": (np.zeros(3), None)})
    pushed = pts[a, 2] - before[a, 2]
    assert np.linalg.norm(pts[a]) == pytest.approx(10.5, abs=1e-6) and pushed > 0.7
    gap = np.linalg.norm(lid0[1] - lid0[0])
    assert pts[b, 2] - before[b, 2] >= pushed - CARRY_SLOPE * gap - 1e-9  # was 0: b stood still
    assert pts[b, 2] > pts[a, 2]  # still in front
    assert np.allclose(pts[far], before[far])  # 5 mm away: untouched


def test_the_closed_upper_lid_meets_the_lower_at_the_inner_corner():
    """The upper lid closed down to the ellipse's margin, which near the built-in face's inner corner lies 2–3 mm
    below the real lower lid: it slid 1.4 mm under the lower lid's front and the two edges crossed in a zigzag.
    Now it stops at the lower lid's own margin (`_other_margin`): neither under it nor short of it by more
    than 0.8 mm."""
    f, rig = load_face_and_rig(None)
    d = Deformer(f, rig)
    for s, name in (("l", "close_t_l_eyelid"), ("r", "close_t_r_eyelid")):
        m = rig.muscle(f"eyelid_upper_{s}")
        x, _, z = d.orbicular_coordinates(m)
        y = (d.deform(_vec(**{name: 1024})) - m.centre) @ m.frame[1]
        up, lo = f.groups[f"eyelid_upper_{s}"], f.groups[f"eyelid_lower_{s}"]
        inner = np.sign(x[rig.feature_points["3.11" if s == "l" else "3.8"]])  # the inner corner's side of x
        for u in inner * np.array([0.75, 0.65, 0.55, 0.45]):
            su, sl = up[np.abs(x[up] / m.a - u) < 0.05], lo[np.abs(x[lo] / m.a - u) < 0.05]
            sl = sl[z[sl] >= z[sl].max() - 1.0]  # the lower lid's front, not its sleeve over the eye
            under = float(y[sl].max() - y[su].min())  # how far the upper lid's edge passed below the lower's
            assert -0.8 < under < 0.8, (s, u, under)


def test_a_closing_upper_lid_draws_the_lower_lid_towards_the_nose(face):
    """The orbicularis shuts the eye towards its medial anchor (`medial_columns`): closing the upper lid moves
    the lower lid's middle towards the inner corner; the upper lid's point keeps to y, the outer corner stays."""
    d, _ = face
    fps = d.rig.feature_points
    eyes = (("l", "close_t_l_eyelid", "3.7", "3.1", "3.9"), ("r", "close_t_r_eyelid", "3.12", "3.2", "3.10"))
    for side, fap_name, outer, upper, lower in eyes:  # 3.7, 3.12: the eyes' outer corners (the standard's names)
        disp = d.deform(_vec(**{fap_name: 1024})) - d.points0
        nose = -np.sign(d.points0[fps[lower], 0])  # towards the midline
        travel = 1024 * float(d.unit[fap(fap_name).index])
        assert disp[fps[lower], 0] * nose > 0.1 * travel, side
        assert abs(disp[fps[upper], 0]) <= 0.02 * travel, side
        assert abs(disp[fps[outer], 0]) < 0.02 * travel, side


def test_a_closing_upper_lid_draws_the_skin_above_its_margin_to_the_crease(face):
    """The upper lid's ring reaches `LID_REACH` × ES0 beyond its margin, whatever the eye's height: on the ICT
    head (its eye 4.95 mm high in a lid 4.6 eye-heights tall) the built-in face's ratio, 3.2 of the eye's height,
    stopped 3.9 mm (0.059·ES0) above the margin, and the lid skin above stayed where the scanned blink's moves
    to the crease. The built-in face keeps its ratio (`LID_RATIO`; the iris test above holds it under 3.3)."""
    from muscles.model import to_frame
    from muscles.rig_build import LID_RATIO

    d, ck = face
    rig = d.rig
    m = next(m for m in rig.muscles if m.name == "eyelid_upper_l")
    if d.face.name != "ict-facekit":
        assert m.outer_ratio == pytest.approx(LID_RATIO["upper"], abs=0.01)
        return
    es0 = 1024 * float(rig.fapu.ES)
    loc = to_frame(d.points0, m.centre, m.frame)
    margin = loc[rig.feature_points["3.1"], 1]
    middle = d.mask("skin") & (np.abs(loc[:, 0]) < 0.2 * m.a) & (loc[:, 2] > -3)
    band = middle & (np.abs(loc[:, 1] - margin - 0.06 * es0) < 0.5)
    assert band.sum() >= 2
    moved = d.deform(_vec(close_t_l_eyelid=600))[:, 1] - d.points0[:, 1]
    travel = moved[rig.feature_points["3.1"]]
    assert travel < -3.0
    assert moved[band].mean() < 0.15 * travel, (moved[band].mean(), travel)


def test_a_closing_upper_lid_brings_the_skin_above_its_outer_corner_down(face):
    """The columns reach past the corners (`LID_COLUMNS`): the skin just beyond the outer corner and above it
    comes down with the lid (ICT-FaceKit's scanned blink moves it 3–5 mm), where it stayed still (1–2% of the
    margin's travel); the corner itself stays."""
    from muscles.model import to_frame

    d, ck = face
    rig = d.rig
    m = next(m for m in rig.muscles if m.name == "eyelid_upper_l")
    loc = to_frame(d.points0, m.centre, m.frame)
    corner = loc[rig.feature_points["3.7"]]
    out = np.sign(corner[0]) * loc[:, 0]
    beyond = d.mask("skin") & (out > m.a) & (out < 1.1 * m.a) & (loc[:, 2] > -3)
    beyond &= (loc[:, 1] > corner[1] + 1) & (loc[:, 1] < corner[1] + 4)
    assert beyond.any()
    moved = d.deform(_vec(close_t_l_eyelid=600)) - d.points0
    travel = moved[rig.feature_points["3.1"], 1]
    assert moved[beyond, 1].mean() < 0.1 * travel < 0  # both downwards
    assert np.linalg.norm(moved[rig.feature_points["3.7"]]) < 0.05 * abs(travel)


def test_closed_lids_show_no_eyeball_at_the_corners(face):
    """Issue 12: the ICT head's closed upper lids showed a sliver of the eyeball at each inner corner, between
    the margin, the caruncle and the lashes (1.13 / 1.02 / 0.60 mm² an eye at close_t 1024 / 1080 / 1200; its
    scanned blink shows none). Measured as a viewer in front sees it (`muscles.faces.showing`: the eyeball's
    pixels 0.02 mm wide in the renderer's front view, lashes and skin covering): at most 0.1 mm² an eye
    closed (a speck 0.3 mm across, about a pixel of a 1280 × 1600 still); the open eye shows over 100 mm²."""
    from muscles.faces.showing import eyeball_showing

    d, _ = face
    assert min(eyeball_showing(d, d.deform(np.zeros(68))).values()) > 100.0
    poses = {t: _vec(close_t_l_eyelid=t, close_t_r_eyelid=t) for t in (1024, 1080, 1200)}
    poses["lower lids too"] = _vec(close_t_l_eyelid=1080, close_t_r_eyelid=1080, close_b_l_eyelid=100,
                                   close_b_r_eyelid=100)  # fmt: skip
    for name, v in poses.items():
        shown = eyeball_showing(d, d.deform(v))
        assert max(shown.values()) <= 0.1, (name, shown)


def test_the_skin_beside_the_outer_corner_comes_down_further_out_than_beside_the_inner(face):
    """The columns' bell (`column_profile`) is wider towards the outer corner (`LID_COLUMNS`): ICT-FaceKit's
    scanned blink brings the skin 1.2–1.35 a out from the eye's middle down 2.4 mm beside the outer corner
    and hardly beside the inner (where the nose is). With one width for both sides (1.15 a) neither moved."""
    from muscles.model import to_frame

    d, _ = face
    rig = d.rig
    m = next(m for m in rig.muscles if m.name == "eyelid_upper_l")
    loc = to_frame(d.points0, m.centre, m.frame)
    moved = d.deform(_vec(close_t_l_eyelid=600)) - d.points0
    travel = moved[rig.feature_points["3.1"], 1]
    share = {}
    for side, corner_id in (("outer", "3.7"), ("inner", "3.11")):
        corner = loc[rig.feature_points[corner_id]]
        out = np.sign(corner[0]) * loc[:, 0]
        band = d.mask("skin") & (out > 1.2 * m.a) & (out < 1.35 * m.a) & (loc[:, 2] > -8)  # (the face curves back)
        band &= (loc[:, 1] > corner[1]) & (loc[:, 1] < corner[1] + 4)
        assert band.any(), side
        share[side] = moved[band, 1].mean() / travel
    assert share["outer"] > 0.05, share
    assert share["inner"] < 0.5 * share["outer"], share
