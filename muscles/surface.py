"""Skin slides over the skull: a mouth corner moved sideways also goes back (or forward) as the face curves.

Why: each FAP moves its region along one axis, but skin rides on a curved face. A mouth corner pulled out
(a smile) goes back around the cheek; corners drawn in (a pucker) come forward. ICT-FaceKit's scanned
shapes show it (the smiling corner: 7 mm out, 9 mm back), and no FAP gives the skin that depth. A vertex
whose face normal is n keeps to the surface when a motion dx along x comes with dz = −(nx/nz)·dx.

* The normal is the face's, not the mesh's: the skin's normal averaged by area within `SMOOTH_MW` × MW0
  (`FaceSlope`); a lip corner's own normal points up, along the mouth slit. The slope is clamped to
  ±`MAX_SLOPE`.
* The feature point slides too: its motion along the FAP's axis is exact (the key invariant), its depth
  follows the face, as a lid's follows the eyeball. Before, the point's own slope was taken off around it
  (fading out over 0.25 MW0) so that it kept to its axis; the scanned smile's corner, 7 mm out, goes 9 mm back,
  and that corner fitted 2.4 mm back (ICT-FaceKit's mouthSmile_L 0.505 unrefined; sliding, 7.1 mm and 0.404).
* Only the lip corners' horizontal FAPs slide (`SLIDING_FAPS`). Vertical motion does not (a raised cheek
  bunches up instead: sliding it made the scanned smile's fit worse); the brows' and the nose's sideways
  FAPs are left alone (no fixture shape measures them); the jaw's shift is rigid.
* A closing upper lid draws the lower lid and the skin under it towards the nose (`medial_columns`).
* The brows' raising FAPs also draw the scalp above the frontalis forward and down over the skull
  (`scalp_columns`): the muscle has no bony origin, so both its ends move.

Linear in the FAP value, so `slide_columns` folds it into the FAP matrix when the deformer builds it: no cost
per frame. Measured in docs/muscles.md ("Fidelity").
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

#: stretch_l/r_cornerlip, inner and outer
SLIDING_FAPS = (6, 7, 53, 54)
#: raise_l/r_i/m/o_eyebrow: the frontalis's FAPs, which also draw the scalp forward (`scalp_columns`)
FRONTALIS_FAPS = (31, 32, 33, 34, 35, 36)
#: The scalp's slide as a share of the brow's rise, and where it begins, reaches its full share, holds it
#: to, and ends (× ES0 from the brow's point): ICT-FaceKit's browInnerUp_L slides the skin over the skull
#: 2.0–2.5 mm for the brow's 5.7 from 0.6 to 1.0 ES0 out, 1.7 at 1.1, 0.3 at 1.25 and still from 1.4 on
SCALP_SHARE, SCALP_START, SCALP_PEAK, SCALP_HOLD, SCALP_END = 0.45, 0.4, 0.75, 1.0, 1.35
#: The forehead bunched between the rising brow and the scalp drawn down: its rise off the skull (along the
#: normal) as a share of the slide's full share, a sin² bump from `BULGE_FROM` to `BULGE_TO` × ES0 from the
#: brow's point. The scan's forehead comes 0.6–0.8 mm out 0.25–0.5 ES0 above the brow, where the skin's
#: slide changes sign, and hardly beyond 0.8 (was a share of the slide itself, which put it where the slide
#: peaks: fit 0.368 → 0.363)
SCALP_BULGE, BULGE_FROM, BULGE_TO = 0.6, 0.2, 0.8
#: The radius (a fraction of MW0) over which the face's normal is averaged.
SMOOTH_MW = 0.25
#: The steepest slope |dz/dx| a sliding vertex takes (45°).
MAX_SLOPE = 1.0


def area_normals(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Per vertex, the sum of its triangles' normals times twice their areas (N,3): summed over a patch, the
    patch's mean normal weighted by area, so a dense fold (a lip's rolled rim) counts as little as it covers."""
    t = np.asarray(triangles)
    fn = np.cross(points[t[:, 1]] - points[t[:, 0]], points[t[:, 2]] - points[t[:, 0]])
    n = np.zeros_like(points)
    for k in range(3):
        np.add.at(n, t[:, k], fn)
    return n


def skin_mask(rig) -> np.ndarray:
    """(N,) bool: the skin, what a fit is measured on and what the face's normal is averaged over. The rig's
    ``skin`` group when it has one, else every vertex outside the rigid parts, tongue and mouth interior."""
    from muscles.rig import RIGID_GROUPS  # noqa: PLC0415

    if "skin" in rig.groups and len(rig.groups["skin"]):
        m = np.zeros(rig.n_vertices, dtype=bool)
        m[rig.groups["skin"]] = True
        return m
    m = np.ones(rig.n_vertices, dtype=bool)
    for g in (*RIGID_GROUPS, "tongue", "mouth_interior"):
        if g in rig.groups:
            m[rig.groups[g]] = False
    return m


class FaceSlope:
    """The face's slope dz/dx at vertices: the skin's normal averaged by area within ``radius`` (mm), clamped
    to ±`MAX_SLOPE`, and off the skin the nearest skin vertex's; each computed once, when first asked for (a
    deformer rebuilds its matrix on every muscle change while tuning)."""

    def __init__(self, points: np.ndarray, triangles: np.ndarray, skin: np.ndarray, radius: float) -> None:
        self.points, self.radius = points, radius
        self.normals = area_normals(points, triangles)
        self.skin, self.skin_ids = np.asarray(skin, bool), np.nonzero(skin)[0]
        self.skin_tree = cKDTree(points[self.skin_ids]) if len(self.skin_ids) else None
        self.known = np.full(len(points), np.nan)

    def normal(self, ids: np.ndarray) -> np.ndarray:
        """The face's unit normal at vertices ``ids`` (len(ids), 3): the skin's normals within the radius."""
        avg = self.normals[ids].copy()
        if self.skin_tree is not None and len(ids):
            near = cKDTree(self.points[ids]).sparse_distance_matrix(self.skin_tree, self.radius,
                                                                    output_type="coo_matrix")  # fmt: skip
            pick = sp.csr_matrix((np.ones(near.nnz), (near.row, near.col)), shape=(len(ids), len(self.skin_ids)))
            summed = pick @ self.normals[self.skin_ids]
            some = np.linalg.norm(summed, axis=1) > 0
            avg[some] = summed[some]
        return avg / np.maximum(np.linalg.norm(avg, axis=1), 1e-12)[:, None]

    def __call__(self, ids: np.ndarray) -> np.ndarray:
        src = np.asarray(ids).copy()
        off = ~self.skin[src]
        if off.any() and self.skin_tree is not None:
            # off the skin (a lip's inner sleeve, the mouth's interior) a vertex takes its nearest skin vertex's
            # slope: their own averages differ from vertex to vertex there, and a corner's slide folded them
            src[off] = self.skin_ids[self.skin_tree.query(self.points[src[off]])[1]]
        new = np.unique(src[np.isnan(self.known[src])])
        if len(new):
            avg = self.normal(new)
            self.known[new] = np.clip(-avg[:, 0] / np.maximum(avg[:, 2], 1e-3), -MAX_SLOPE, MAX_SLOPE)
        return self.known[src]


def slide_columns(matrix: sp.csc_matrix, slope_of) -> sp.csc_matrix:
    """``matrix`` (3N × 68) with depth rows added to the columns of the `SLIDING_FAPS`: each vertex a column
    moves by dx also moves by dz = slope · dx, ``slope_of(ids)`` giving the face's dz/dx there."""
    m = matrix.tocsc()
    rows, cols, vals = [], [], []
    for n in SLIDING_FAPS:
        col = m[:, n - 1].tocoo()
        x = col.row % 3 == 0
        ids, dx = col.row[x] // 3, col.data[x]
        if not len(ids):
            continue
        rows.append(3 * ids + 2)
        cols.append(np.full(len(ids), n - 1))
        vals.append(dx * slope_of(ids))
    if not rows:
        return m
    add = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=m.shape)
    out = (m + add).tocsc()
    out.sum_duplicates()
    return out


def scalp_columns(deformer) -> sp.csc_matrix:
    """(3N × 68) depth-and-height rows for the frontalis's FAPs (`FRONTALIS_FAPS`): the scalp drawn forward.

    The frontalis has no bony origin: it runs from the brows' skin up to the galea aponeurotica, which the
    occipitalis holds from behind; contracting, it raises the brows *and* draws the scalp forward (Gray's
    Anatomy, "Occipitofrontalis"). ICT-FaceKit's browInnerUp_L shows it: the brow goes up 5.7 mm, the skin
    from the hairline up slides 2.0–2.5 mm over the skull towards it (down on the forehead, forward on the
    temples), and the forehead between bunches. So a brow FAP also moves the skin beyond its muscle's reach
    towards the brow's point, along the face (the direction to the point kept in the face's tangent plane),
    by `SCALP_SHARE` of the FAP's motion, rising by sin² from `SCALP_START` × ES0 from the brow's point to
    `SCALP_PEAK`, held to `SCALP_HOLD`, falling by cos² to 0 at `SCALP_END`; and out along the normal by
    `SCALP_BULGE` of that share in a bump between `BULGE_FROM` and `BULGE_TO`, where the skin is squeezed
    between the rising brow and the descending scalp. Only above the brow's point, only on the skin the muscle
    may move, shared along the brow and across the midline as the brow's own weights are. The feature point
    and the brows keep their motion (the key invariant); linear in the value.

    Was the direction −y in the tangent plane: the temples' skin, whose tangent plane holds little of −y,
    hardly moved where the scan's comes 1.2–1.9 mm forward (fit 0.380 → 0.368 with the hold). The direction's
    sideways part is left out: the scan's scalp moves 0.3 mm sideways at most, and moving it towards the
    point made the fit worse (0.334 → 0.341).
    """
    from muscles.model import midline_share  # noqa: PLC0415
    from muscles.rig import ParallelMuscle  # noqa: PLC0415

    rig, p = deformer.rig, deformer.points0
    es0 = 1024.0 * float(rig.fapu.ES)
    skin = skin_mask(rig)
    rows, cols, vals = [], [], []
    for m in rig.muscles:
        if not isinstance(m, ParallelMuscle) or m.point not in rig.feature_points:
            continue
        for n in (f for f in m.faps if f in FRONTALIS_FAPS):
            c = rig.fp_position(m.point, p)
            d = np.linalg.norm(p - c, axis=1)
            ok = skin & (d > min(SCALP_START, BULGE_FROM) * es0) & (d < SCALP_END * es0) & (p[:, 1] > c[1])
            for g in m.rules.exclude:
                ok &= ~deformer.mask(g)
            ids = np.nonzero(ok)[0]
            if not len(ids):
                continue
            t = np.clip((d[ids] - SCALP_START * es0) / ((SCALP_PEAK - SCALP_START) * es0), 0.0, 1.0)
            u = np.clip((d[ids] - SCALP_HOLD * es0) / ((SCALP_END - SCALP_HOLD) * es0), 0.0, 1.0)
            b = np.clip((d[ids] - BULGE_FROM * es0) / ((BULGE_TO - BULGE_FROM) * es0), 0.0, 1.0)
            share = np.clip((p[ids, 1] - c[1]) / (SCALP_START * es0), 0.0, 1.0)  # none level with the brow
            if m.rules.midline > 0:
                share *= midline_share(p[ids, 0], deformer.midline_x, float(c[0]), m.rules.midline)
            if m.family in deformer.families:
                share *= deformer.families[m.family].share(p[ids], m.name)
            slide = share * np.sin(t * np.pi / 2) ** 2 * np.cos(u * np.pi / 2) ** 2
            bulge = share * SCALP_BULGE * np.sin(b * np.pi) ** 2
            nrm = deformer._slope.normal(ids)
            toward = c - p[ids]
            toward -= nrm * np.einsum("ij,ij->i", toward, nrm)[:, None]  # kept in the tangent plane
            toward /= np.maximum(np.linalg.norm(toward, axis=1), 1e-12)[:, None]
            vec = SCALP_SHARE * deformer.unit[n - 1] * (slide[:, None] * toward + bulge[:, None] * nrm)
            for axis in (1, 2):  # not sideways (below)
                rows.append(3 * ids + axis)
                cols.append(np.full(len(ids), n - 1))
                vals.append(vec[:, axis])
    shape = (3 * len(p), 68)
    if not rows:
        return sp.csc_matrix(shape)
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=shape)


#: The lower lid's slide towards the nose as the upper lid closes: its share of the upper lid's motion, and
#: where along the eye (0 the inner corner, 1 the outer) it begins, peaks and ends (`medial_columns`)
MEDIAL_SHARE, MEDIAL_FROM, MEDIAL_PEAK, MEDIAL_TO = 0.27, -0.25, 0.45, 1.0
#: The upper lid's own slide towards the nose: its share of the lid's own closing motion, and where along the
#: eye it peaks (it ends at the lid's point; `upper_lid_slide`). ICT-FaceKit's eyeBlink_L slides its margin
#: 0.26–0.33 of its own descent 0.1–0.3 of the way out, none at 3.1; at 0.2 the built-in face's closed upper
#: lid stopped 0.87 mm short of its lower lid 0.65 of the way to its inner corner (0.72 at 0.15, 0.65 before,
#: `tests/test_lids.py` allows 0.8; 0.35 fit eyeBlink_L 0.326, 0.15 0.344). Was 0.08 of a band of height.
UPPER_MEDIAL_SHARE, UPPER_MEDIAL_PEAK = 0.15, 0.3
#: eye: (closing FAP of the upper lid, inner corner, outer corner, upper and lower lid's middle points); the
#: standard names corners by the face's side: 3.11 the left eye's right (inner) one, 3.8 the right eye's left
MEDIAL_EYES = {"eye_l": (19, "3.11", "3.7", "3.1", "3.9"), "eye_r": (20, "3.8", "3.12", "3.2", "3.10")}
#: The upper lids' closing FAPs, whose muscles' weights the upper lid's slide follows (`upper_lid_slide`)
UPPER_LID_FAPS = frozenset(e[0] for e in MEDIAL_EYES.values())


def _medial_frame(deformer, fap_no: int):
    """An eye's frame for its slides towards the nose: (t along the eye per vertex, 0 at the inner corner and 1
    at the outer; the inner-to-outer unit vector `toward` the nose in the xy plane; the lid points' heights and
    the eye's height; the lid point's t), or None where the face lacks the points or the FAP has no muscle."""
    rig, p = deformer.rig, deformer.points0
    fps = rig.feature_points
    eye = next((e for e in MEDIAL_EYES.values() if e[0] == fap_no), None)
    if eye is None or not all(k in fps for k in eye[1:]) or not rig.muscles_for_fap(fap_no):
        return None
    _, inner, outer, upper, lower = eye
    a, b = p[fps[inner]], p[fps[outer]]
    y_up, y_lo = p[fps[upper], 1], p[fps[lower], 1]
    h = y_up - y_lo
    if h <= 0:
        return None
    span = b[:2] - a[:2]
    t = ((p[:, :2] - a[:2]) @ span) / float(span @ span)
    toward = np.array([a[0] - b[0], a[1] - b[1], 0.0])
    toward /= max(float(np.linalg.norm(toward)), 1e-12)
    t_up = float(((p[fps[upper], :2] - a[:2]) @ span) / float(span @ span))
    return t, toward, y_up, y_lo, h, t_up, a


def _slide_mask(deformer, w: np.ndarray, a: np.ndarray, h: float) -> np.ndarray:
    """``w`` kept on the face's skin only: not the socket behind the eye, not the brows (in place)."""
    p = deformer.points0
    w[~skin_mask(deformer.rig)] = 0.0
    w[p[:, 2] < a[2] - h] = 0.0  # the skin of the face, not the socket behind it
    for g in ("brow_l", "brow_r"):  # a closing eye leaves the brows alone, as its lid muscle does
        w[deformer.mask(g)] = 0.0
    return w


def upper_lid_slide(deformer, fap_no: int) -> "tuple[np.ndarray, np.ndarray] | None":
    """The upper lid's own slide towards the nose as it closes: per vertex, the share (N,) of its own closing
    motion by which it also moves along `toward` (3,), or None.

    The scanned blink (ICT-FaceKit's eyeBlink_L at the fitted close_t 939) moves the upper lid's margin
    −1.05/−1.66/−2.12 mm towards the nose 0.1/0.2/0.3 of the way out from the inner corner, as much as the lower
    lid beneath it (−1.46/−1.98/−2.43), and its point 3.1 hardly. So the slide goes with the lid's own closing
    (`muscles.lids.lid_weights` untangles the two together): what comes down, comes down and nasally, by
    `UPPER_MEDIAL_SHARE` × a sin²/cos² bump along the eye that peaks at `UPPER_MEDIAL_PEAK` and is 0 from the
    lid's point on (which moves along y only: the key invariant). Before, the slide was a band of height
    (from half-way up the eye to 0.7 of its height above the lid's point) that gave the margin near the inner
    corner, lower than 3.1, 0.2-0.6 mm: the lower lid slid 1.2-1.7 mm under it and the eyeball showed between
    them and the caruncle with the lid closed."""
    frame = _medial_frame(deformer, fap_no)
    if frame is None:
        return None
    t, toward, _y_up, _y_lo, h, t_up, a = frame
    rise = np.clip((t - MEDIAL_FROM) / (UPPER_MEDIAL_PEAK - MEDIAL_FROM), 0.0, 1.0)
    fall = np.clip((t - UPPER_MEDIAL_PEAK) / max(t_up - UPPER_MEDIAL_PEAK, 1e-9), 0.0, 1.0)
    share = UPPER_MEDIAL_SHARE * np.sin(rise * np.pi / 2) ** 2 * np.cos(fall * np.pi / 2) ** 2
    return _slide_mask(deformer, share, a, h), toward


def medial_columns(deformer) -> sp.csc_matrix:
    """(3N × 68) rows by which a closing upper lid also draws the lower lid and the skin below it towards the
    nose, and itself (`upper_lid_slide`).

    One muscle, the orbicularis oculi, closes the eye, and its lid fibres are anchored at the medial palpebral
    ligament: in a blink the lower lid moves nasally while the upper comes down (Doane 1980, "Interactions of
    eyelids and tears in corneal wetting and the dynamics of the normal human eyeblink", Am J Ophthalmol 89).
    ICT-FaceKit's eyeBlink_L shows it: the lower lid and the skin under it 2.7 mm towards the nose, most a
    third of the way out from the inner corner, none at the outer, for the upper lid's 10 mm. So the upper
    lid's closing FAP moves the skin from half-way down the eye to 0.9 of the eye's height below the lower
    lid's point by `MEDIAL_SHARE` of its own motion along the outer-to-inner corner line, a sin²/cos² bump
    along the eye (`MEDIAL_FROM` … `MEDIAL_TO`); the upper lid's point keeps its motion (the key invariant),
    the lower lid's point only moves sideways. Linear in the value, built once (after the muscles' weights:
    the upper lid's slide goes with its own weights).
    """
    p = deformer.points0
    rows, cols, vals = [], [], []
    for fap_no, *_ in MEDIAL_EYES.values():
        frame = _medial_frame(deformer, fap_no)
        if frame is None:
            continue
        t, toward, y_up, y_lo, h, t_up, a = frame
        rise = np.clip((t - MEDIAL_FROM) / (MEDIAL_PEAK - MEDIAL_FROM), 0.0, 1.0)
        fall = np.clip((t - MEDIAL_PEAK) / (MEDIAL_TO - MEDIAL_PEAK), 0.0, 1.0)
        along = np.sin(rise * np.pi / 2) ** 2 * np.cos(fall * np.pi / 2) ** 2
        y = p[:, 1]
        top = np.clip((y_lo + 0.5 * h - y) / (0.3 * h), 0.0, 1.0)  # 0 from half-way up the eye
        bottom = np.clip((y - (y_lo - 0.9 * h)) / (0.5 * h), 0.0, 1.0)  # 0 from 0.9 h under the lower lid
        w = _slide_mask(deformer, MEDIAL_SHARE * along * np.sin(top * np.pi / 2) ** 2
                        * np.sin(bottom * np.pi / 2) ** 2, a, h)  # fmt: skip
        share, _ = upper_lid_slide(deformer, fap_no)
        w += share * deformer.weights(fap_no)  # the lid's own weights: its slide goes with its closing
        ids = np.nonzero(w > 1e-9)[0]
        for axis in (0, 1):
            rows.append(3 * ids + axis)
            cols.append(np.full(len(ids), fap_no - 1))
            vals.append(deformer.unit[fap_no - 1] * w[ids] * toward[axis])
    shape = (3 * len(p), len(deformer.unit))
    if not rows:
        return sp.csc_matrix(shape)
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=shape)


#: raise_l/r_i_eyebrow: the inner brows, whose rise also draws the skin of the nose up (`nasal_columns`)
INNER_BROW_FAPS = (31, 32)
#: The nose's share of its inner brow's rise at the nose's top (the glabella), falling linearly to 0 at its
#: bottom: ICT-FaceKit's browInnerUp_L lifts the glabella 0.36–0.43 of the fitted brow's 5.6 mm, the nose's
#: side 0.2 at the tip's height, 0.1 at the nostrils. Was 0.18, falling over the lowest 0.4 of the height
#: only: the upper nose then came up 1.2 mm short (fit 0.363 → 0.334)
NASAL_SHARE = 0.4


def nasal_columns(deformer) -> sp.csc_matrix:
    """(3N × 68) height rows for the inner brows' raising FAPs (`INNER_BROW_FAPS`): the nose's skin drawn up.

    The inner brow is lifted by the frontalis's medial fibres, which blend into the procerus over the nasal
    bones; the skin of the nose moves with it, less than the brow (the brows fade out towards the nose group,
    see "Brows" in docs/muscles.md, so they do not drag the nose bridge as far as themselves). ICT-FaceKit's
    browInnerUp_L: the glabella 2.0–2.4 mm and the nose's side 0.6–1.2 mm for the fitted brow's 5.6. So the
    skin of the nose group moves up by `NASAL_SHARE` of the FAP's motion at the nose's top, falling linearly
    with height to 0 at its bottom; the skin in the brow's fade zone around the nose blends from it to the
    brow's own weight (so nothing jumps at the group's edge); shared across the midline, excluded as the brow
    is, and faded towards the still lid by the brow's own fade (without it, anger creased the built-in face's
    skin between the nose and the inner corner of the eye). The brows' points keep their motion (they lie
    outside the fade zone). Linear in the value.
    """
    rig, p = deformer.rig, deformer.points0
    nose = deformer.mask("nose") & skin_mask(rig)
    shape = (3 * len(p), len(deformer.unit))
    if not nose.any():
        return sp.csc_matrix(shape)
    from muscles.model import midline_share, parallel_falloff  # noqa: PLC0415
    from muscles.rig import ParallelMuscle  # noqa: PLC0415

    tree = cKDTree(p[nose])
    bottom, top = float(p[nose, 1].min()), float(p[nose, 1].max())
    ramp = np.clip((p[:, 1] - bottom) / max(top - bottom, 1e-9), 0.0, 1.0)
    skin = skin_mask(rig)
    rows, cols, vals = [], [], []
    for m in rig.muscles:
        faps = [f for f in m.faps if f in INNER_BROW_FAPS] if isinstance(m, ParallelMuscle) else []
        if not faps or m.point not in rig.feature_points or "nose" not in m.rules.fade:
            continue
        c = rig.fp_position(m.point, p)
        reach = min(float(m.rules.fade["nose"]), 0.9 * float(tree.query(c)[0]))  # as `Deformer.apply_rules`
        d, _ = tree.query(p, distance_upper_bound=reach)
        ok = skin & (d < reach) & (p[:, 1] < c[1])
        for g in m.rules.exclude:
            ok &= ~deformer.mask(g)
        ids = np.nonzero(ok)[0]
        w = NASAL_SHARE * ramp[ids] * parallel_falloff(np.minimum(d[ids], reach), reach)
        for g, dist in m.rules.fade.items():  # and towards the still lid, by the brow's own fade
            if g != "nose":
                w *= deformer.fade(g, dist, ids, c)
        if m.rules.midline > 0:
            w *= midline_share(p[ids, 0], deformer.midline_x, float(c[0]), m.rules.midline)
        for n in faps:
            rows.append(3 * ids + 1)
            cols.append(np.full(len(ids), n - 1))
            vals.append(deformer.unit[n - 1] * w)
    if not rows:
        return sp.csc_matrix(shape)
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=shape)


def skin_slide_rows(deformer) -> sp.csc_matrix:
    """The skin's slides beyond the muscles' reach, added to the FAP matrix once: the scalp with the brows
    (`scalp_columns`), the lower lid towards the nose (`medial_columns`), the nose with the inner brows
    (`nasal_columns`)."""
    return scalp_columns(deformer) + medial_columns(deformer) + nasal_columns(deformer)
