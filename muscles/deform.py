"""FAPs in, vertex positions out: the muscle model as a sparse linear map plus the rigid rotations.

A frame is ``neutral + M @ fap`` with ``M`` a (3N × 68) sparse matrix whose column k holds, for every vertex
the FAP's muscle reaches, ``weight × FAPU_k × direction_k`` (weights come from the neutral face only; the lip
corners' sideways motion also goes round the curved face, `muscles.surface`), then:

* the eyelids keep their distance to the eyeball's centre as they move, so a closing lid slides over the
  eye instead of cutting through it (a z correction on the few lid vertices);
* the eyes turn rigidly about their pivots (FAPs 23–26, after thrust 27/28 and pupil dilation 29/30, which
  are linear columns of M);
* the head turns rigidly about 7.1 (FAPs 48–50), fading out down the neck.

Changing a muscle's parameters recomputes that muscle's weights only (`update_muscle`); assembling M from the
cached per-muscle weights is a single sparse construction. See docs/muscles.md for the rules.

Why one module near 600 lines: building M, the support check and the frame share one state (the
muscles' contributions); the parts that stand alone already live apart (`jaw`, `lids`, `riders`, `surface`,
`model`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from codec.faps import DIRECTION, FAPS, N_FAPS, fap
from muscles import model
from muscles.jaw import JawRotation, jaw_for
from muscles.lids import LidSlide, LidSlides, gaze_follow, lid_weights
from muscles.lips import blend_web, lips_for
from muscles.model import ellipse_distance, hat_weights, orbicular_falloff, parallel_falloff, rotation_2d, to_frame
from muscles.resolve import couple_lips, lip_counterpart
from muscles.riders import Riders
from muscles.rig import OrbicularMuscle, ParallelMuscle, Rig, RigError
from muscles.surface import SMOOTH_MW, UPPER_LID_FAPS, FaceSlope, skin_mask, skin_slide_rows, slide_columns

EYE_ROTATION_FAPS = {"eye_l": (23, 25), "eye_r": (24, 26)}  # (yaw, pitch)
EYE_THRUST_FAPS = {"eye_l": 27, "eye_r": 28}
PUPIL_FAPS = {"eye_l": 29, "eye_r": 30}
HEAD_FAPS = (48, 49, 50)  # pitch, yaw, roll
TONGUE_ROLL = 47
OPEN_JAW = 3
LID_FAPS = {"eye_l": (19, 21, 41), "eye_r": (20, 22, 42)}  # FAPs that move a lid (41/42 lift the cheek under it)
#: push_b/t_lip: a pucker pushes the lips forward as a whole, out to and past the corners (ICT-FaceKit's
#: mouthPucker): each moves both lips' band, sharing it with the other (`model.lip_push_share`), and the skin
#: around it by the distance to the band, up and down counted PUSH_TALL × (the scan: the nose's base and the
#: chin move a quarter or less of the lips, the cheeks beside the corners much more)
PUSH_FAPS, PUSH_TALL = {16, 17}, 1.5
#: A raised mouth corner carries the skin round it out to these MW0 (CORNER_REACH_OUT straight out,
#: `model.corner_reach_towards`), easing over EASE_MW across a group the lips move less, as attenuations do
CORNER_REACH, CORNER_REACH_OUT, EASE_MW = 0.7, 1.4, 0.3
#: The FAP that fixes each weight's point of reference: the weight there must be 1 (the key invariant).
WEIGHT_TOLERANCE = 0.02


@dataclass
class Contribution:
    """One muscle's weights for one FAP: vertex ids and weights in [0, 1]."""

    fap: int
    idx: np.ndarray
    w: np.ndarray


class Deformer:
    """Deforms one face with one rig. ``deform(fap68)`` returns new (N,3) positions; the neutral face is kept."""

    #: pressed lips stop at contact, joined lips shear as one sheet (`muscles.lips`); the scalp and the lower lid
    #: slide as a 3-D head's (`muscles.surface`); a photo face has its own rules for both
    lip_contact = skin_slides = True

    def __init__(self, face, rig: Rig) -> None:
        if rig.n_vertices != face.n_vertices:
            raise RigError(
                f"rig for face {rig.face!r} has {rig.n_vertices} vertices, face {face.name!r} has {face.n_vertices}"
            )
        self.face = face
        self.rig = rig
        self.points0 = np.ascontiguousarray(face.points, dtype=np.float64)
        self.n = len(self.points0)
        self.unit = rig.fapu.per_fap()
        self._masks: dict[str, np.ndarray] = {}
        self._edges: dict[str, np.ndarray] = {}  # per attenuated group, `model.signed_edge_distance`
        self._ease_mm = EASE_MW * 1024.0 * float(rig.fapu.MW)
        self._contrib: dict[str, list[Contribution]] = {m.name: [] for m in rig.muscles}
        self._special: list[Contribution] = []  # linear columns that are no muscle's: thrust, pupils, tongue roll
        self._special_vec: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # fap -> (idx, (k,3) vectors per unit)
        self._jaw: JawRotation | None = None  # open_jaw as a rotation (a jaw muscle with a hinge)
        self._lips = lips_for(self)  # pressed lips stop at contact (muscles.lips)
        self._build_families()
        for m in rig.muscles:
            self._contrib[m.name] = self.muscle_contributions(m)
        if self.lip_contact:  # the lips' joined corners shear as one sheet (muscles.lips)
            blend_web(self)
        self._build_rigid()
        self._riders = Riders(rig, self.points0)  # lashes on their lids (rig.attached)
        self._slope = FaceSlope(self.points0, face.triangles, skin_mask(rig), SMOOTH_MW * 1024.0 * float(rig.fapu.MW))
        self._scalp = skin_slide_rows(self) if self.skin_slides else 0  # the scalp, lower lid and nose (surface.py)
        self._assemble()
        self._check_support()

    # ------------------------------------------------------------------------------------------ groups
    def mask(self, group: str) -> np.ndarray:
        """Boolean (N,) membership of a rig group (empty when the rig has no such group)."""
        if group not in self._masks:
            m = np.zeros(self.n, dtype=bool)
            if group in self.rig.groups:
                m[self.rig.groups[group]] = True
            self._masks[group] = m
        return self._masks[group]

    def apply_rules(self, w: np.ndarray, rules, idx: np.ndarray, keep: "np.ndarray | None" = None,
                     anchor: "np.ndarray | None" = None, carry: "np.ndarray | None" = None) -> np.ndarray:  # fmt: skip
        """Apply a muscle's knowledge rules to its weights ``w`` on vertices ``idx``.

        Order: fades (never on ``keep``, the follow groups; a fade never reaches the control point ``anchor``:
        where the group lies closer, it shortens to 90% of that distance), then holds (near the point the
        weight becomes factor × ``carry``, whatever the fades made of it), then only / exclude / attenuate,
        which always win, so an excluded group stays still even beside a held point. A ``midline`` share
        (with the control point ``anchor`` telling the muscle's side) comes after the holds.
        """
        w = np.array(w, dtype=np.float64)
        for g, dist in rules.fade.items():  # never on ``keep``
            w *= np.where(False if keep is None else keep, 1.0, self.fade(g, dist, idx, anchor))
        for fp_id, (factor, dist) in rules.hold.items():
            if fp_id in self.rig.feature_points or fp_id in self.rig.virtual_points:
                near = np.linalg.norm(self.points0[idx] - self.rig.fp_position(fp_id, self.points0), axis=1)
                h = parallel_falloff(near, dist)
                target = factor * (np.ones(len(idx)) if carry is None else carry)
                w = w * (1.0 - h) + target * h
        if rules.midline > 0 and anchor is not None and len(idx):
            w *= model.midline_share(self.points0[idx, 0], self.midline_x, float(anchor[0]), rules.midline)
        if rules.only:
            inside = np.zeros(len(idx), dtype=bool)
            for g in rules.only:
                inside |= self.mask(g)[idx]
            w[~inside] = 0.0
        for g in rules.exclude:
            w[self.mask(g)[idx]] = 0.0
        for g, a in rules.attenuate.items():  # eased across the group's edge where the control point is known
            w *= np.where(self.mask(g), a, 1.0)[idx] if anchor is None else self._attenuation(g, float(a), anchor)[idx]
        return w

    def fade(self, group: str, dist: float, idx: np.ndarray, anchor: "np.ndarray | None" = None) -> np.ndarray:
        """A fade rule's factor on vertices ``idx`` (1 where the face lacks the group; see `apply_rules`)."""
        if not self.mask(group).any() or not len(idx):
            return np.ones(len(idx))
        tree = cKDTree(self.points0[self.mask(group)])
        dist = dist if anchor is None else min(dist, 0.9 * float(tree.query(anchor)[0]))
        d = tree.query(self.points0[idx], distance_upper_bound=dist)[0]
        return 1.0 - parallel_falloff(np.minimum(d, dist), dist)

    def _attenuation(self, group: str, factor: float, anchor: np.ndarray) -> np.ndarray:
        """(N,) `model.eased_attenuation` of a group (its edge distance once per deformer: a tuner rebuilds)."""
        if group not in self._edges:
            self._edges[group] = model.signed_edge_distance(self.points0, self.mask(group), self._ease_mm)
        inside = self.points0[self.mask(group)]
        return model.eased_attenuation(self._edges[group], inside, factor, self._ease_mm, anchor)

    @property
    def midline_x(self) -> float:
        """The face's midline: the head pivot's x (7.1), else x = 0."""
        return float(self.rig.virtual_points["7.1"][0]) if "7.1" in self.rig.virtual_points else 0.0

    # ------------------------------------------------------------------------------------------ muscles
    def _build_families(self) -> None:
        """A family (a brow's three muscles) shares out along the line of its points, each falloff from that line."""
        self.families: dict[str, model.Family] = {}
        fams: dict[str, list[ParallelMuscle]] = {}
        for m in self.rig.muscles:
            if isinstance(m, ParallelMuscle) and m.family:
                fams.setdefault(m.family, []).append(m)
        for fam, ms in fams.items():
            if len(ms) < 2:
                continue
            pts = np.array([self.rig.fp_position(m.point, self.points0) for m in ms])
            self.families[fam] = model.Family.of([m.name for m in ms], pts)

    def muscle_contributions(self, m) -> list[Contribution]:
        """One muscle's weights as (FAP, vertices, weights) columns. A hook: a subclass may override it (calling
        this one) to adjust a muscle's weights for its kind of face, as the photo deformer does."""
        if isinstance(m, ParallelMuscle):
            if set(m.faps) & PUSH_FAPS:
                return self._push_weights(m)
            if m.hinge is not None and OPEN_JAW in m.faps:
                return self._jaw_weights(m)
            return self._parallel_weights(m)
        return self._orbicular_weights(m)

    def _jaw_weights(self, m: ParallelMuscle) -> list[Contribution]:
        """The jaw turns on its hinge (muscles/jaw.py, `jaw_for`); open_jaw becomes the rotation, thrust and shift
        stay linear columns with the same shares."""
        self._jaw = jaw_for(self, m)
        ids = self._jaw.ids
        return [Contribution(f, ids, self._jaw.w) for f in m.faps if f != OPEN_JAW]

    def _parallel_weights(self, m: ParallelMuscle) -> list[Contribution]:
        p = self.points0
        fam = self.families.get(m.family)
        dist = model.polyline_distance(p, fam.line if fam else self.rig.fp_position(m.point, p)[None])
        if m.rules.follow:
            follow = np.zeros(self.n, dtype=bool)
            for g in m.rules.follow:
                follow |= self.mask(g)
            if follow.any():
                c = self.rig.fp_position(m.point, p)
                carry = np.ones(self.n)  # how much of the control point's motion each vertex carries
                if m.hinge is not None:
                    arm = np.hypot(p[:, 1] - m.hinge[1], p[:, 2] - m.hinge[2])
                    carry = np.clip(arm / max(float(np.hypot(c[1] - m.hinge[1], c[2] - m.hinge[2])), 1e-9), 0, 1)
                f_ids = np.nonzero(follow)[0]
                tree = cKDTree(p[f_ids])
                dist, near = tree.query(p, distance_upper_bound=m.radius)
                found = near < len(f_ids)
                scale = np.zeros(self.n)
                scale[found] = carry[f_ids[near[found]]]
                scale[follow] = carry[follow]
                dist[follow] = 0.0
                # the control point moves fully even where the face put it outside the follow groups
                d_pt = np.linalg.norm(p - c, axis=1)
                closer = d_pt < dist
                dist[closer], scale[closer] = d_pt[closer], 1.0
        idx = np.nonzero(dist < m.radius)[0]
        follow_idx = carry_idx = None
        w = parallel_falloff(dist[idx], m.radius)
        if m.rules.follow and follow.any():
            follow_idx, carry_idx = follow[idx], carry[idx]
            w = w * scale[idx]
        w = self.apply_rules(w, m.rules, idx, follow_idx, self.rig.fp_position(m.point, p), carry_idx)
        if fam:
            w = w * fam.share(p[idx], m.name)
        keep = w > 1e-9
        return [Contribution(f, idx[keep], w[keep]) for f in m.faps]

    def _push_weights(self, m: ParallelMuscle) -> list[Contribution]:
        """A lip push: the lips as one band, each lip's own side in the middle, both alike at the corners
        (`model.lip_push_share`); the skin by its distance to the band, by cos² (the paper's cos ends with a
        slope: at its reach it creased the skin below the lips in CH and ou)."""
        p = self.points0
        up, lo = self.mask("upper_lip"), self.mask("lower_lip")
        tall = np.array([1.0, PUSH_TALL, 1.0])
        near = [cKDTree(p[g] * tall).query(p * tall)[0] if g.any() else np.full(self.n, np.inf) for g in (up, lo)]
        dist = np.where(up | lo, 0.0, np.minimum(*near))
        idx = np.nonzero(dist < m.radius)[0]
        above = (up | (~lo & (near[0] <= near[1])))[idx]  # a lip vertex is its lip's; skin the nearer lip's
        mid = self.midline_x
        corners = [abs(float(self.rig.fp_position(c, p)[0]) - mid) for c in ("2.4", "2.5")]
        w = parallel_falloff(dist[idx], m.radius) ** 2 * model.lip_push_share(
            p[idx, 0] - mid, above if 17 in m.faps else ~above, *corners)
        w = self.apply_rules(w, m.rules, idx)
        keep = w > 1e-9
        return [Contribution(f, idx[keep], w[keep]) for f in m.faps]

    def orbicular_coordinates(self, m: OrbicularMuscle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each vertex's (x, y) in the muscle's ellipse frame and its depth along the normal."""
        local = to_frame(self.points0, m.centre, m.frame)
        xy = local[:, :2] @ rotation_2d(m.angle)
        return xy[:, 0], xy[:, 1], local[:, 2]

    def _orbicular_weights(self, m: OrbicularMuscle) -> list[Contribution]:
        p = self.points0
        x, y, depth = self.orbicular_coordinates(m)
        dn = ellipse_distance(x, y, m.a, m.b)
        ctl_ids = [self.rig.feature_points[c.point] for c in m.controls + m.inner]
        front = min(0.0, float(depth[ctl_ids].min()))  # depth falloff starts behind the deepest control point
        wdepth = parallel_falloff(np.maximum(0.0, front - depth), m.depth)
        blend = self.mask(m.blend_group).copy() if m.blend_group else np.zeros(self.n, dtype=bool)
        if m.inner:  # the contour points themselves split between the contours, whatever group holds them
            blend[ctl_ids] = True
        inner_grp = np.zeros(self.n, dtype=bool)
        for g in m.inner_groups:
            inner_grp |= self.mask(g)
        side = np.ones(self.n, dtype=bool)
        if m.half != "all":
            side = y >= 0 if m.half == "upper" else y < 0
            if m.half_group:
                side = side | self.mask(m.half_group)
        corners = self._mouth_corners(m)  # a corner's rise reaches further than the ring
        reach = ((dn <= m.outer_ratio) | (sum(corners.values(), np.zeros(self.n)) > 0) | blend | inner_grp) & (
            side & (wdepth > 0))
        idx = np.nonzero(reach)[0]
        base = self.apply_rules(wdepth[idx], m.rules, idx)
        if m.param == "angle":  # along the ellipse by angle (an eyelid), 0 at the +x end, π at the −x end
            par = np.arctan2(np.abs(y) / m.b, x / m.a)
        else:  # along it by x (a lip, whose inner contour has no usable angle when the mouth is closed)
            par = np.clip(x / m.a, -1.0, 1.0)
        s = par[idx]

        def s_of(points: list[str]) -> np.ndarray:
            return np.array([par[self.rig.feature_points[q]] for q in points])

        lam = np.where(inner_grp[idx], 0.0, 1.0)
        if m.inner:
            b_idx = np.nonzero(blend[idx])[0]
            if len(b_idx):
                order_in = np.argsort(s_of([c.point for c in m.inner]))
                order_out = np.argsort(s_of([c.point for c in m.controls]))
                line_in = np.array([self.rig.fp_position(m.inner[i].point, p) for i in order_in])
                line_out = np.array([self.rig.fp_position(m.controls[i].point, p) for i in order_out])
                q = p[idx[b_idx]]
                d_in = model.polyline_distance(q, line_in)
                d_out = model.polyline_distance(q, line_out)
                lam[b_idx] = d_in / np.maximum(d_in + d_out, 1e-12)
                # a lip vertex beyond the outer ellipse belongs to the outer contour, as the skin beside it does
                lam[b_idx[dn[idx[b_idx]] >= 1.0]] = 1.0
        if m.inner:
            # the mouth: inside the outer ellipse the inner/outer split λ takes the place of sin(dn·π/2); outside
            # it lip and skin alike follow `radius_falloff`, so a lip beyond the outer contour moves as skin does
            radial = np.where(dn[idx] <= 1.0, 1.0, model.radius_falloff(dn[idx], m.outer_ratio))
        else:
            paper = orbicular_falloff(np.minimum(dn[idx], m.outer_ratio), m.outer_ratio)
            radial = np.where(inner_grp[idx], 1.0, paper)
        out: list[Contribution] = []
        if m.param == "angle" and m.half != "all" and any(m.half_group in e.lid_groups for e in self.rig.eyes.values()):
            ctl = [c for c in m.controls if c.faps]  # a lid over a 3-D eye: by columns (muscles.lids.lid_weights)
            knots = np.array([x[self.rig.feature_points[c.point]] for c in ctl])
            corners = [self.rig.feature_points[c.point] for c in m.controls if not c.faps]
            far = max(corners, key=lambda v: abs(p[v, 0] - self.midline_x), default=None)
            outer = 1.0 if far is None or x[far] >= 0 else -1.0  # the outer corner's side
            ws = lid_weights(x[idx], y[idx], dn[idx], m, knots, base, (idx, p, self.face.triangles, self), outer)
            return [Contribution(f, idx[w > 1e-9], w[w > 1e-9]) for c, w in zip(ctl, ws) for f in c.faps]
        s_out = s  # where a lip vertex lies along the outer contour (`model.between_contours`)
        if m.inner and len(m.inner) == len(m.controls):
            s_out = model.between_contours(s, lam, s_of([c.point for c in m.inner]),
                                           s_of([c.point for c in m.controls]))  # fmt: skip
        for controls, share, sc in ((m.controls, lam * radial, s_out), (m.inner, (1.0 - lam) * radial, s)):
            if not controls or not any(c.faps for c in controls):
                continue
            hats = hat_weights(sc, s_of([c.point for c in controls]))
            if m.param == "angle":  # a lid with no 3-D eye under it (a photo's): along the ellipse by angle
                hats = np.sqrt(hats)
            knots = s_of([c.point for c in controls])
            for c, h, k in zip(controls, hats, knots):
                for f in c.faps:  # a lip's sideways FAP (a corner's stretch) draws the lip along evenly
                    along = model.sideways_share(sc, knots[np.argmin(np.abs(knots))], k) if (
                        m.inner and DIRECTION[f - 1][0] != 0) else h  # fmt: skip
                    up = c.point in corners and DIRECTION[f - 1][1] != 0  # a corner's rise: the ring or its reach
                    w = base * (lam * np.maximum(radial, corners[c.point][idx]) if up else share) * along
                    keep = w > 1e-9
                    out.append(Contribution(f, idx[keep], w[keep]))
        return out

    def _mouth_corners(self, m: OrbicularMuscle) -> dict[str, np.ndarray]:
        """A lip muscle's corners (`model.ring_corners`), each with its reach (`model.corner_reach`)."""
        mw0 = 1024 * float(self.rig.fapu.MW)
        return model.corner_reach(self.points0, model.ring_corners(m, self.rig.feature_points, self.points0),
                                  CORNER_REACH * mw0, CORNER_REACH_OUT * mw0,
                                  [(self.mask(g), a) for g, a in m.rules.attenuate.items()], EASE_MW * mw0)  # fmt: skip

    # ------------------------------------------------------------------------------------------ rigid parts
    def _build_rigid(self) -> None:
        p = self.points0
        self._eyes: dict[str, dict] = {}
        for key, eye in self.rig.eyes.items():
            ids = np.unique(np.concatenate([self.rig.groups[g] for g in eye.groups]))
            pupil = self.rig.groups[eye.pupil_group]
            fp = "3.5" if key == "eye_l" else "3.6"
            centre = self.rig.fp_position(fp, p) if fp in self.rig.feature_points else p[pupil].mean(axis=0)
            axis = centre - eye.pivot
            axis = axis / np.linalg.norm(axis)
            rel = p[pupil] - eye.pivot
            radial = rel - np.outer(rel @ axis, axis)
            rmax = float(np.linalg.norm(radial, axis=1).max()) or 1.0
            # dilation: the pupil's diameter grows by value × IRISD (its radius by half that)
            self._special_vec[PUPIL_FAPS[key]] = (pupil, radial / rmax * 0.5)
            self._special_vec[EYE_THRUST_FAPS[key]] = (ids, np.tile([0.0, 0.0, 1.0], (len(ids), 1)))
            lids = [self.rig.groups[g] for g in eye.lid_groups] or [np.zeros(0, dtype=np.int64)]
            # all that this eye's lid muscles move slides over the eye, not only the lid groups (skin they drag)
            dragged = [c.idx for m in self.rig.muscles if isinstance(m, OrbicularMuscle) and m.param == "angle"
                       and m.half_group in eye.lid_groups for c in self._contrib.get(m.name, [])]  # fmt: skip
            slide = LidSlide(p, eye.pivot, ids, np.unique(np.concatenate([*lids, *dragged])), self.face.triangles)
            self._eyes[key] = {"ids": ids, "pivot": eye.pivot, "slide": slide}
        self._slides = LidSlides({key: e["slide"] for key, e in self._eyes.items()})
        self._tongue_ok = False
        if self.rig.tongue_group and "6.3" in self.rig.feature_points:
            t = self.rig.groups[self.rig.tongue_group]
            xmid = self.rig.fp_position("6.1", p)[0] if "6.1" in self.rig.feature_points else p[t, 0].mean()
            vec = np.zeros((len(t), 3))
            vec[:, 1] = np.abs(p[t, 0] - xmid)  # mm per radian: the borders rise, the midline stays
            self._special_vec[TONGUE_ROLL] = (t, vec)
            self._tongue_ok = True
        self._head = None
        if self.rig.head is not None:
            h = self.rig.head
            w = np.ones(self.n)
            if h.neck_group:
                neck = self.mask(h.neck_group)
                if neck.any() and (~neck).any():
                    # the turn blends from the head (all of it) to the neck's bottom rim (none) over the whole
                    # neck, by the share t of the way down, so a 30° turn shears the throat and nape gently
                    ny = p[neck, 1]
                    rim = p[neck][ny <= ny.min() + 0.03 * (ny.max() - ny.min())]
                    up, _ = cKDTree(p[~neck]).query(p[neck])
                    down, _ = cKDTree(rim).query(p[neck])
                    w[neck] = np.sin(np.pi / 2 * down / np.maximum(up + down, 1e-12)) ** 2
            rest = np.nonzero(w < 1.0 - 1e-12)[0]  # the neck: turned by part of the angle, or not at all
            self._head = {"pivot": h.pivot, "w": w, "rest": rest, "w_rest": w[rest]}

    # ------------------------------------------------------------------------------------------ assembly
    def _assemble(self) -> None:
        rows, cols, vals = [], [], []
        for contribs in self._contrib.values():
            for c in contribs:
                d = DIRECTION[c.fap - 1] * self.unit[c.fap - 1]
                for axis in np.nonzero(d)[0]:
                    rows.append(3 * c.idx + axis)
                    cols.append(np.full(len(c.idx), c.fap - 1))
                    vals.append(c.w * d[axis])
        for f, (idx, vec) in self._special_vec.items():
            u = self.unit[f - 1]
            for axis in range(3):
                nz = vec[:, axis] != 0
                rows.append(3 * idx[nz] + axis)
                cols.append(np.full(int(nz.sum()), f - 1))
                vals.append(vec[nz, axis] * u)
        r = np.concatenate(rows) if rows else np.zeros(0, np.int64)
        c = np.concatenate(cols) if cols else np.zeros(0, np.int64)
        v = np.concatenate(vals) if vals else np.zeros(0)
        self.matrix = sp.csc_matrix((v, (r, c)), shape=(3 * self.n, N_FAPS))
        self.matrix.sum_duplicates()
        self.matrix = slide_columns(self.matrix, self._slope)  # skin slides over the skull
        self.matrix = (self.matrix + self._scalp).tocsc()
        # the frame's one product: the FAP columns, then the jaw's four (see JawRotation.columns)
        self._full = self.matrix
        if self._jaw is not None:
            self._full = sp.hstack([self.matrix, self._jaw.columns(self.points0, self.n)], format="csc")

    def update_muscle(self, name: str) -> None:
        """Recompute one muscle's weights after its parameters changed (its family too), then reassemble M."""
        m = self.rig.muscle(name)
        names = [name]
        if isinstance(m, ParallelMuscle) and m.family:
            names = [x.name for x in self.rig.muscles if isinstance(x, ParallelMuscle) and x.family == m.family]
            self._build_families()
        for nm in names:
            self._contrib[nm] = self.muscle_contributions(self.rig.muscle(nm))
        if self.lip_contact:
            blend_web(self, names)
        if self.skin_slides and UPPER_LID_FAPS & set(m.all_faps()):
            self._scalp = skin_slide_rows(self)  # the upper lid's slide to the nose goes with its weights
        self._assemble()
        self._check_support()

    # ------------------------------------------------------------------------------------------ queries
    def weights(self, key: "str | int") -> np.ndarray:
        """Per-vertex weight (N,) in [0, 1] of a muscle (by name) or of a FAP (by number or name), for heat maps."""
        out = np.zeros(self.n)
        if isinstance(key, str) and key in self._contrib:
            for c in self._contrib[key]:
                out[c.idx] = np.maximum(out[c.idx], c.w)
            return out
        number = fap(key).number
        for contribs in self._contrib.values():
            for c in contribs:
                if c.fap == number:
                    out[c.idx] += c.w
        if number == OPEN_JAW and self._jaw is not None:
            out[self._jaw.ids] += self._jaw.w
        if number in self._special_vec:
            idx, vec = self._special_vec[number]
            mag = np.linalg.norm(vec, axis=1)
            out[idx] = mag / (mag.max() or 1.0)
        for key_eye, (yaw, pitch) in EYE_ROTATION_FAPS.items():
            if number in (yaw, pitch) and key_eye in self._eyes:
                out[self._eyes[key_eye]["ids"]] = 1.0
        if number in HEAD_FAPS and self._head is not None:
            out[:] = self._head["w"]
        return np.clip(out, 0.0, 1.0)

    def _check_support(self) -> None:
        sup, why = set(), {}  # supported FAPs; the others, with why
        driven = {c.fap for contribs in self._contrib.values() for c in contribs}
        has_vertex = self.rig.feature_points
        for f in FAPS[2:]:
            n, fp = f.number, f.feature_point
            if n in HEAD_FAPS:
                ok, reason = self._head is not None, "the rig has no head pivot (feature point 7.1)"
            elif any(n in v for v in EYE_ROTATION_FAPS.values()) or n in EYE_THRUST_FAPS.values():
                key = "eye_l" if n in (23, 25, 27) else "eye_r"
                ok = key in self._eyes
                reason = f"the face has no rigid {key.replace('_', ' ')} (eyeball, iris and pupil groups, pivot)"
            elif n in PUPIL_FAPS.values():
                ok, reason = n in self._special_vec, "the face has no pupil group"
            elif n == OPEN_JAW and self._jaw is not None:
                w = self.point_share(n)
                ok = abs(w - 1.0) <= WEIGHT_TOLERANCE
                reason = f"the jaw's share at feature point {fp} is {w:.0%}, not 100%"
            elif n == TONGUE_ROLL:
                ok, reason = self._tongue_ok, "the face has no tongue with its border 6.3"
            elif fp not in has_vertex:
                ok, reason = False, f"feature point {fp} has no vertex on this face"
            elif n not in driven:
                ok, reason = False, "no muscle of the rig drives it"
            else:
                w = self.point_share(n)
                ok = abs(w - 1.0) <= WEIGHT_TOLERANCE
                reason = f"its muscles move feature point {fp} by {w:.0%} of the FAP, not 100%"
            if ok:
                sup.add(n)
            else:
                why[n] = reason
        self.supported_faps: frozenset[int] = frozenset(sup)
        self.unsupported_faps: dict[int, str] = why

    def point_share(self, number: int) -> float:
        """How much of FAP ``number``'s motion its feature point gets from the muscles (1.0 = all of it); a lip
        FAP's inner/outer counterpart counts too where the FAP alone falls short (`couple_lips` moves both)."""
        fp, pair = fap(number).feature_point, lip_counterpart(number)
        own = self.share_at_point((number,), fp)
        return own if pair is None or abs(own - 1.0) <= WEIGHT_TOLERANCE else self.share_at_point((number, pair), fp)

    def share_at_point(self, faps: "tuple[int, ...]", fp_id: str) -> float:
        """The summed weight of these FAPs' muscle columns at the feature point's vertex."""
        v = self.rig.feature_points[fp_id]
        if self._jaw is not None and OPEN_JAW in faps:
            hit = self._jaw.w[self._jaw.ids == v]
            return float(hit.sum()) + sum(float(c.w[c.idx == v].sum()) for cs in self._contrib.values() for c in cs
                                          if c.fap in faps)  # fmt: skip
        return sum(float(c.w[c.idx == v].sum()) for cs in self._contrib.values() for c in cs if c.fap in faps)

    # ------------------------------------------------------------------------------------------ the frame
    def displacement(self, faps: np.ndarray) -> np.ndarray:
        """The linear part only: (N,3) displacements of M @ faps."""
        return (self.matrix @ faps).reshape(self.n, 3)

    def head_matrix(self, faps: np.ndarray) -> np.ndarray:
        """The head rotation of FAPs 48–50 as a 4×4 transform about 7.1 (identity without a head pivot).

        With ``deform(faps, head=False)`` a viewport can apply it as the actor's matrix instead of turning every
        vertex (the neck then turns with the head, without its fade).
        """
        m = np.eye(4)
        if self._head is None:
            return m
        f = np.asarray(faps, dtype=np.float64)
        R = model.head_rotation(*(f[n - 1] * self.unit[n - 1] for n in HEAD_FAPS))
        c = self._head["pivot"]
        m[:3, :3] = R
        m[:3, 3] = c - R @ c
        return m

    def deform(self, faps: np.ndarray, out: np.ndarray | None = None, head: bool = True,
               couple: bool = True) -> np.ndarray:
        """Vertex positions (N,3) float64 for a length-68 FAP vector in FAPU (indices 0, 1 are ignored).

        ``head=False`` leaves out the head rotation (`head_matrix`); ``couple=False`` the inner/outer lip fill-in
        (`muscles.resolve.couple_lips`), for a fit that needs each FAP's own motion."""
        faps = np.asarray(faps, dtype=np.float64)
        if faps.shape != (N_FAPS,):
            raise ValueError(f"a FAP vector has {N_FAPS} values, got shape {faps.shape}")
        f = np.empty(self._full.shape[1])  # a copy: the lids' gaze follow adds to it; then the jaw's columns
        f[:N_FAPS] = couple_lips(faps) if couple else faps
        f[:2] = 0.0
        for key, e in self._eyes.items():  # the lids follow the eye's pitch: added to the lid FAPs
            gaze_follow(f, EYE_ROTATION_FAPS[key][1], LID_FAPS[key][:2], self.unit, e["slide"].surface.front)
        if self._jaw is not None:
            f[N_FAPS:] = self._jaw.coefficients(f[OPEN_JAW - 1] * self.unit[OPEN_JAW - 1])
        pts = (self._full @ f).reshape(self.n, 3)  # contiguous: the steps below write through it
        pts += self.points0  # in place: a second (N, 3) array costs its allocation and first touch
        au = self.unit  # rotations: the unit of FAPs 23-26 and 48-50 is AU in radians
        if self._lips is not None and self.lip_contact:
            self._lips.resolve(pts, self.points0)
        moves = {}  # the eyes that turned, thrust or had a lid moved: muscles.lids.LidSlides turns them, slides lids
        for key, e in self._eyes.items():
            yaw, pitch = (f[n - 1] * au[n - 1] for n in EYE_ROTATION_FAPS[key])
            thrust = f[EYE_THRUST_FAPS[key] - 1] * au[EYE_THRUST_FAPS[key] - 1]
            rot = model.eye_rotation(yaw, pitch) if yaw or pitch else None
            if rot is not None or thrust or any(f[n - 1] for n in LID_FAPS[key]):
                moves[key] = (e["pivot"] + np.array([0.0, 0.0, thrust]), rot)
        self._slides.apply(pts, moves)
        if self._riders:  # after the lids, before the head
            self._riders.apply(pts)
        if self._head is not None and head:
            pitch, yaw, roll = (f[n - 1] * au[n - 1] for n in HEAD_FAPS)
            if pitch or yaw or roll:
                h, R = self._head, model.head_rotation(pitch, yaw, roll)
                # all about c, the neck's vertices by their share of the angle
                fade = (h["rest"], h["w_rest"], *model.axis_angle(R)) if len(h["rest"]) else None
                model.turn_rows(pts, R, h["pivot"], fade)
        if out is not None:
            out[...] = pts
        return pts if out is None else out

    def warm_up(self) -> None:
        """Deform one frame that runs every compiled step (lips pressed, lids slid over turned eyes, the head
        turned): numba then compiles the kernels (a cold cache: seconds, once) or loads them from its cache now,
        not on the first frame a user waits for."""
        f = np.zeros(N_FAPS)
        for name, value in (("raise_b_midlip", 500), ("lower_t_midlip", 250), ("close_t_l_eyelid", 500),
                            ("yaw_l_eyeball", 20000), ("pitch_r_eyeball", 10000), ("head_pitch", 5000)):  # fmt: skip
            f[fap(name).index] = value
        self.deform(f)

    def feature_point_positions(self, pts: np.ndarray) -> dict[str, np.ndarray]:
        return {k: pts[v] for k, v in self.rig.feature_points.items()}
