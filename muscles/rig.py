"""The rig: everything the deformer needs to know about one face, as a versioned JSON file.

A rig holds the face's feature points (vertex ids, plus virtual points such as 7.1), its FAPU, its named
vertex groups, the pivots of the rigid parts and the muscles with their knowledge rules. It is derived from
a face by `build_rig` (the default rig, calibrated and imported faces), tuned in the editor, and saved with
`save_rig`. `load_rig` validates every field and names the one that is wrong (``muscles[3].radius: must be
> 0``), so a hand-edited rig fails with a message a person can act on.

The muscle layout is a table (`LAYOUT`) with sizes in proportion to the face's FAPU, so one layout fits any
face; `docs/muscles.md` describes each muscle and rule.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from codec.errors import FbaError
from codec.faps import fap
from codec.fapu import Fapu
from muscles.versioned import declare

RIG_FILE = declare("fba-studio-rig", 1)
FORMAT, SCHEMA_VERSION = RIG_FILE.name, RIG_FILE.version
DEFAULT_RIG_PATH = Path(__file__).resolve().parents[1] / "assets" / "rigs" / "default.json"
FAPU_KINDS = ("ES", "ENS", "MNS", "MW", "IRISD")

#: Groups that are rigid bodies or separate organs: no skin muscle may move them (the deformer moves them).
RIGID_GROUPS = ("eyeball_l", "eyeball_r", "iris_l", "iris_r", "pupil_l", "pupil_r", "teeth_upper", "teeth_lower")


class RigError(FbaError):
    """A rig that cannot be used: the message names the file and the field (``muscles[3].radius``)."""


@dataclass
class Rules:
    """Knowledge rules of one muscle (the paper's "points on another feature do not move, or move less").

    exclude:   groups the muscle never moves (the upper lip for a lower-lip FAP, the eyelid for a brow FAP);
    attenuate: groups it moves by a factor in [0, 1];
    follow:    groups that move rigidly with the control point (the jaw, lower teeth and chin for open_jaw);
               with follow groups, the falloff is measured from the nearest follow vertex instead of the point;
    only:      if not empty, the muscle moves these groups and nothing else (the tongue);
    fade:      {group: mm}: the weight falls smoothly to 0 over that distance towards the group, so skin that
               borders an excluded part (the fold above an eyelid) does not tear away from it;
    hold:      {feature point: [factor, mm]}: near that point the muscle moves only ``factor`` of its motion,
               blending back to full over the distance (the mouth corners follow the jaw by half);
    midline:   mm (0: off): the muscle shares the face's midline with its mirror twin: full weight on its
               own side beyond that distance from x = 0, none on the other side beyond it, cos² between, so
               a left and a right brow raised together move the glabella no more than one, and one brow
               leaves the other still.
    """

    exclude: list[str] = field(default_factory=list)
    attenuate: dict[str, float] = field(default_factory=dict)
    follow: list[str] = field(default_factory=list)
    only: list[str] = field(default_factory=list)
    fade: dict[str, float] = field(default_factory=dict)
    hold: dict[str, list[float]] = field(default_factory=dict)
    midline: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"exclude": list(self.exclude), "attenuate": dict(self.attenuate), "follow": list(self.follow),
                "only": list(self.only), "fade": {g: float(v) for g, v in self.fade.items()},
                "hold": {k: [float(f), float(r)] for k, (f, r) in self.hold.items()},
                **({"midline": float(self.midline)} if self.midline else {})}  # fmt: skip

    def groups(self) -> set[str]:
        return set(self.exclude) | set(self.attenuate) | set(self.follow) | set(self.only) | set(self.fade)


@dataclass
class ParallelMuscle:
    """A muscle attached at a control feature point: D = Δ·cos(d/R·π/2) inside the radius R.

    ``unit`` is the FAPU kind the radius scales with when the layout moves to another face. Muscles of one
    ``family`` (the three points of a brow) share out their overlap so that equal values move evenly. With a
    ``hinge`` (the jaw joint), follow-group vertices move in proportion to their distance from the hinge's
    left-right axis, 1 at the control point, as a jaw turning on its joint does (the chin more than the lip).
    """

    name: str
    point: str
    radius: float
    faps: list[int]
    rules: Rules = field(default_factory=Rules)
    unit: str = "ES"
    family: str | None = None
    hinge: np.ndarray | None = None

    kind = "parallel"

    def to_dict(self) -> dict[str, Any]:
        return {"type": "parallel", "name": self.name, "point": self.point, "radius": float(self.radius),
                "faps": list(self.faps), "unit": self.unit, "family": self.family,
                "hinge": None if self.hinge is None else [float(x) for x in self.hinge],
                "rules": self.rules.to_dict()}  # fmt: skip

    def all_faps(self) -> list[int]:
        return list(self.faps)


@dataclass
class Control:
    """A control point on an orbicular muscle's contour and the FAPs that move it (none: an anchor that holds)."""

    point: str
    faps: list[int]

    def to_dict(self) -> dict[str, Any]:
        return {"point": self.point, "faps": list(self.faps)}


@dataclass
class OrbicularMuscle:
    """A ring muscle (half of the mouth, one eyelid) around a control ellipse in the face's local plane.

    centre, a, b, angle: the control ellipse (a along the frame's u axis turned by angle); frame: rows
    (u, v, normal), normal out of the face; outer_ratio R > 1: the weight reaches 0 at x²/a² + y²/b² = R;
    depth: falloff behind the plane (mm), so the back of the head never moves; half: the side of the
    ellipse it drives ("upper", "lower", or "all"), with ``half_group`` counted on its side wherever its
    vertices lie. Controls sit on the contour; along it, the FAPs share out by a smooth partition of unity.
    With ``inner`` controls (the mouth's inner lip contour), the vertices of ``blend_group`` split between
    the inner and the outer contour by their distance to each, and ``inner_groups`` follow the inner one.
    """

    name: str
    centre: np.ndarray
    a: float
    b: float
    angle: float
    frame: np.ndarray
    outer_ratio: float
    depth: float
    controls: list[Control]
    half: str = "all"
    half_group: str | None = None
    inner: list[Control] = field(default_factory=list)
    blend_group: str | None = None
    inner_groups: list[str] = field(default_factory=list)
    rules: Rules = field(default_factory=Rules)
    unit: str = "MW"
    param: str = "x"

    kind = "orbicular"

    def to_dict(self) -> dict[str, Any]:
        return {
            "type": "orbicular", "name": self.name, "centre": [float(x) for x in self.centre],
            "a": float(self.a), "b": float(self.b), "angle": float(self.angle),
            "frame": [[float(x) for x in row] for row in self.frame], "outer_ratio": float(self.outer_ratio),
            "depth": float(self.depth), "half": self.half, "half_group": self.half_group,
            "controls": [c.to_dict() for c in self.controls], "inner": [c.to_dict() for c in self.inner],
            "blend_group": self.blend_group, "inner_groups": list(self.inner_groups), "unit": self.unit,
            "param": self.param, "rules": self.rules.to_dict(),
        }  # fmt: skip

    def all_faps(self) -> list[int]:
        return sorted({f for c in self.controls + self.inner for f in c.faps})


Muscle = ParallelMuscle | OrbicularMuscle


@dataclass
class EyeRig:
    """A rigid eye: its groups rotate about ``pivot`` (the eyeball centre) for FAPs 23–26, move for 27/28."""

    pivot: np.ndarray
    groups: list[str]
    pupil_group: str
    lid_groups: list[str]

    def to_dict(self) -> dict[str, Any]:
        return {"pivot": [float(x) for x in self.pivot], "groups": list(self.groups), "pupil_group": self.pupil_group,
                "lid_groups": list(self.lid_groups)}  # fmt: skip


@dataclass
class HeadRig:
    """Head rotation (FAPs 48–50) about ``pivot`` (7.1), blended over the whole ``neck_group`` (issue 13;
    ``neck_falloff``, the old fade length in mm, is no longer used and kept so older rigs load)."""

    pivot: np.ndarray
    neck_group: str | None
    neck_falloff: float

    def to_dict(self) -> dict[str, Any]:
        return {"pivot": [float(x) for x in self.pivot], "neck_group": self.neck_group,
                "neck_falloff": float(self.neck_falloff)}  # fmt: skip


@dataclass
class Rig:
    """One face's rig. ``face`` names the face file it was built for; ``n_vertices`` guards against mismatches."""

    face: str
    n_vertices: int
    feature_points: dict[str, int]
    virtual_points: dict[str, np.ndarray]
    fapu: Fapu
    groups: dict[str, np.ndarray]
    muscles: list[Muscle]
    eyes: dict[str, EyeRig] = field(default_factory=dict)
    head: HeadRig | None = None
    tongue_group: str | None = None
    version: int = SCHEMA_VERSION
    #: {FAP number: (lo, hi)} in FAP units: where that FAP alone neither folds the skin nor pushes a lid into
    #: the eye (`muscles.faces.check.fold_free_ranges`); a slider's default span. Empty: not measured.
    fold_free: dict[int, tuple[int, int]] = field(default_factory=dict)
    #: {rider group: anchor group}: each rider vertex moves as the anchor vertex nearest it at rest (lashes
    #: on their lids: hair cards ride on the skin instead of being bent by the muscles)
    attached: dict[str, str] = field(default_factory=dict)

    def muscle(self, name: str) -> Muscle:
        for m in self.muscles:
            if m.name == name:
                return m
        raise KeyError(f"no muscle named {name!r} (muscles: {', '.join(m.name for m in self.muscles)})")

    def muscles_for_fap(self, number: int) -> list[Muscle]:
        return [m for m in self.muscles if number in m.all_faps()]

    def fp_position(self, fp_id: str, points: np.ndarray) -> np.ndarray:
        if fp_id in self.feature_points:
            return np.asarray(points[self.feature_points[fp_id]], dtype=np.float64)
        if fp_id in self.virtual_points:
            return np.asarray(self.virtual_points[fp_id], dtype=np.float64)
        raise KeyError(f"feature point {fp_id} is not on this rig's face")

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": self.version,
            "face": self.face,
            "n_vertices": int(self.n_vertices),
            "feature_points": {k: int(v) for k, v in self.feature_points.items()},
            "virtual_points": {k: [float(x) for x in v] for k, v in self.virtual_points.items()},
            "fapu": {k: float(self.fapu[k]) for k in FAPU_KINDS},
            "groups": {k: [int(i) for i in v] for k, v in self.groups.items()},
            "eyes": {k: e.to_dict() for k, e in self.eyes.items()},
            "head": self.head.to_dict() if self.head else None,
            "tongue_group": self.tongue_group,
            "fold_free": {fap(n).name: [int(lo), int(hi)] for n, (lo, hi) in sorted(self.fold_free.items())},
            "attached": dict(self.attached),
            "muscles": [m.to_dict() for m in self.muscles],
        }
