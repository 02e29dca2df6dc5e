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

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from codec.atomic import atomic_write
from codec.errors import FbaError
from codec.faps import N_FAPS, fap
from codec.fapu import Fapu, FapuError
from codec.fdp import FEATURE_POINT_IDS
from muscles.model import fit_ellipse, plane_frame, to_frame

FORMAT = "fba-studio-rig"
SCHEMA_VERSION = 1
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
               blending back to full over the distance (the mouth corners follow the jaw by half).
    """

    exclude: list[str] = field(default_factory=list)
    attenuate: dict[str, float] = field(default_factory=dict)
    follow: list[str] = field(default_factory=list)
    only: list[str] = field(default_factory=list)
    fade: dict[str, float] = field(default_factory=dict)
    hold: dict[str, list[float]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"exclude": list(self.exclude), "attenuate": dict(self.attenuate), "follow": list(self.follow),
                "only": list(self.only), "fade": {g: float(v) for g, v in self.fade.items()},
                "hold": {k: [float(f), float(r)] for k, (f, r) in self.hold.items()}}  # fmt: skip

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
    """Head rotation (FAPs 48–50) about ``pivot`` (7.1); the ``neck_group`` fades out over ``neck_falloff`` mm."""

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
            "muscles": [m.to_dict() for m in self.muscles],
        }


# --------------------------------------------------------------------------------------------- validation
class _Reader:
    """Typed access to a JSON tree that raises RigError naming the field's path."""

    def __init__(self, where: str) -> None:
        self.where = where

    def fail(self, path: str, message: str) -> RigError:
        return RigError(f"{self.where}: {path}: {message}")

    def get(self, obj: dict, key: str, path: str, default: Any = ...) -> Any:
        if not isinstance(obj, dict):
            raise self.fail(path, f"must be an object, got {type(obj).__name__}")
        if key not in obj:
            if default is ...:
                raise self.fail(f"{path}.{key}" if path else key, "is missing")
            return default
        return obj[key]

    def number(self, v: Any, path: str, low: float | None = None, low_open: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise self.fail(path, f"must be a number, got {v!r}")
        if low is not None and (v <= low if low_open else v < low):
            raise self.fail(path, f"must be {'>' if low_open else '>='} {low:g}, got {v!r}")
        return float(v)

    def string(self, v: Any, path: str, allow_none: bool = False) -> str | None:
        if v is None and allow_none:
            return None
        if not isinstance(v, str) or not v:
            raise self.fail(path, f"must be a non-empty string, got {v!r}")
        return v

    def vec3(self, v: Any, path: str) -> np.ndarray:
        if not isinstance(v, list) or len(v) != 3:
            raise self.fail(path, f"must be a list of 3 numbers, got {v!r}")
        return np.array([self.number(x, f"{path}[{i}]") for i, x in enumerate(v)])

    def str_list(self, v: Any, path: str) -> list[str]:
        if not isinstance(v, list):
            raise self.fail(path, f"must be a list, got {type(v).__name__}")
        return [self.string(x, f"{path}[{i}]") for i, x in enumerate(v)]


def _check_fp(r: _Reader, fp_id: Any, path: str) -> str:
    if fp_id not in FEATURE_POINT_IDS:
        raise r.fail(path, f"{fp_id!r} is not a feature point id (2.1 .. 11.6)")
    return fp_id


def _check_faps(r: _Reader, v: Any, path: str) -> list[int]:
    if not isinstance(v, list):
        raise r.fail(path, f"must be a list of FAP numbers, got {v!r}")
    out = []
    for i, n in enumerate(v):
        if isinstance(n, bool) or not isinstance(n, int) or not 3 <= n <= N_FAPS:
            raise r.fail(f"{path}[{i}]", f"must be a low-level FAP number 3..{N_FAPS}, got {n!r}")
        out.append(n)
    return out


def _rules(r: _Reader, d: Any, path: str) -> Rules:
    if d is None:
        return Rules()
    if not isinstance(d, dict):
        raise r.fail(path, "must be an object")
    unknown = set(d) - {"exclude", "attenuate", "follow", "only", "fade", "hold"}
    if unknown:
        raise r.fail(path, f"unknown rule(s) {', '.join(sorted(unknown))} (exclude, attenuate, follow, only, fade, "
                     "hold)")  # fmt: skip
    hold = {}
    for k, v in (d.get("hold") or {}).items():
        _check_fp(r, k, f"{path}.hold.{k}")
        if not isinstance(v, list) or len(v) != 2:
            raise r.fail(f"{path}.hold.{k}", "must be [factor, distance in mm]")
        f = r.number(v[0], f"{path}.hold.{k}[0]", low=0.0)
        if f > 1:
            raise r.fail(f"{path}.hold.{k}[0]", f"must be in 0..1, got {f:g}")
        hold[k] = [f, r.number(v[1], f"{path}.hold.{k}[1]", low=0.0, low_open=True)]
    fade_raw = d.get("fade", {})
    if not isinstance(fade_raw, dict):
        raise r.fail(f"{path}.fade", "must be an object {group: distance in mm}")
    fade = {g: r.number(v, f"{path}.fade.{g}", low=0.0, low_open=True) for g, v in fade_raw.items()}
    att = d.get("attenuate", {})
    if not isinstance(att, dict):
        raise r.fail(f"{path}.attenuate", "must be an object {group: factor}")
    attenuate = {}
    for g, f in att.items():
        f = r.number(f, f"{path}.attenuate.{g}", low=0.0)
        if f > 1:
            raise r.fail(f"{path}.attenuate.{g}", f"must be in 0..1, got {f:g}")
        attenuate[g] = f
    return Rules(
        exclude=r.str_list(d.get("exclude", []), f"{path}.exclude"),
        attenuate=attenuate,
        follow=r.str_list(d.get("follow", []), f"{path}.follow"),
        only=r.str_list(d.get("only", []), f"{path}.only"),
        fade=fade,
        hold=hold,
    )


def _controls(r: _Reader, v: Any, path: str) -> list[Control]:
    if not isinstance(v, list):
        raise r.fail(path, "must be a list of {point, faps}")
    return [
        Control(_check_fp(r, r.get(c, "point", f"{path}[{i}]"), f"{path}[{i}].point"),
                _check_faps(r, r.get(c, "faps", f"{path}[{i}]"), f"{path}[{i}].faps"))
        for i, c in enumerate(v)
    ]  # fmt: skip


def _muscle(r: _Reader, d: Any, path: str) -> Muscle:
    kind = r.get(d, "type", path)
    name = r.string(r.get(d, "name", path), f"{path}.name")
    rules = _rules(r, d.get("rules"), f"{path}.rules")
    unit = r.get(d, "unit", path, "ES")
    if unit not in FAPU_KINDS:
        raise r.fail(f"{path}.unit", f"must be one of {', '.join(FAPU_KINDS)}, got {unit!r}")
    if kind == "parallel":
        return ParallelMuscle(
            name=name,
            point=_check_fp(r, r.get(d, "point", path), f"{path}.point"),
            radius=r.number(r.get(d, "radius", path), f"{path}.radius", low=0.0, low_open=True),
            faps=_check_faps(r, r.get(d, "faps", path), f"{path}.faps"),
            rules=rules,
            unit=unit,
            family=r.string(d.get("family"), f"{path}.family", allow_none=True),
            hinge=None if d.get("hinge") is None else r.vec3(d["hinge"], f"{path}.hinge"),
        )
    if kind == "orbicular":
        frame = r.get(d, "frame", path)
        if not isinstance(frame, list) or len(frame) != 3:
            raise r.fail(f"{path}.frame", "must be 3 rows (u, v, normal) of 3 numbers")
        fr = np.vstack([r.vec3(row, f"{path}.frame[{i}]") for i, row in enumerate(frame)])
        if not np.allclose(fr @ fr.T, np.eye(3), atol=1e-6):
            raise r.fail(f"{path}.frame", "must be orthonormal (rows u, v, normal)")
        half = r.get(d, "half", path, "all")
        if half not in ("upper", "lower", "all"):
            raise r.fail(f"{path}.half", f"must be upper, lower or all, got {half!r}")
        ratio = r.number(r.get(d, "outer_ratio", path), f"{path}.outer_ratio")
        if not ratio > 1:
            raise r.fail(f"{path}.outer_ratio", f"must be > 1, got {ratio:g}")
        m = OrbicularMuscle(
            name=name,
            centre=r.vec3(r.get(d, "centre", path), f"{path}.centre"),
            a=r.number(r.get(d, "a", path), f"{path}.a", low=0.0, low_open=True),
            b=r.number(r.get(d, "b", path), f"{path}.b", low=0.0, low_open=True),
            angle=r.number(r.get(d, "angle", path, 0.0), f"{path}.angle"),
            frame=fr,
            outer_ratio=ratio,
            depth=r.number(r.get(d, "depth", path), f"{path}.depth", low=0.0, low_open=True),
            controls=_controls(r, r.get(d, "controls", path), f"{path}.controls"),
            half=half,
            half_group=r.string(d.get("half_group"), f"{path}.half_group", allow_none=True),
            inner=_controls(r, d.get("inner", []), f"{path}.inner"),
            blend_group=r.string(d.get("blend_group"), f"{path}.blend_group", allow_none=True),
            inner_groups=r.str_list(d.get("inner_groups", []), f"{path}.inner_groups"),
            rules=rules,
            unit=unit,
            param=r.get(d, "param", path, "x"),
        )
        if m.param not in ("x", "angle"):
            raise r.fail(f"{path}.param", f"must be 'x' or 'angle', got {m.param!r}")
        if not m.controls:
            raise r.fail(f"{path}.controls", "must hold at least one control point")
        if m.inner and not m.blend_group:
            raise r.fail(f"{path}.blend_group", "is needed when inner controls are given")
        return m
    raise r.fail(f"{path}.type", f"must be 'parallel' or 'orbicular', got {kind!r}")


def rig_from_dict(d: Any, where: str = "rig") -> Rig:
    """Build and validate a Rig from its JSON tree; RigError names the first bad field."""
    r = _Reader(where)
    if not isinstance(d, dict):
        raise RigError(f"{where}: the top level must be a JSON object")
    if r.get(d, "format", "") != FORMAT:
        raise r.fail("format", f"must be {FORMAT!r}, got {d.get('format')!r}")
    version = r.get(d, "version", "")
    if version != SCHEMA_VERSION:
        raise r.fail("version", f"{version!r} is not supported (this program reads version {SCHEMA_VERSION})")
    n = int(r.number(r.get(d, "n_vertices", ""), "n_vertices", low=1))
    fps_raw = r.get(d, "feature_points", "")
    if not isinstance(fps_raw, dict):
        raise r.fail("feature_points", "must be an object {fp id: vertex id}")
    fps = {}
    for k, v in fps_raw.items():
        _check_fp(r, k, f"feature_points.{k}")
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < n:
            raise r.fail(f"feature_points.{k}", f"must be a vertex id in 0..{n - 1}, got {v!r}")
        fps[k] = v
    vps = {}
    for k, v in (r.get(d, "virtual_points", "", {}) or {}).items():
        _check_fp(r, k, f"virtual_points.{k}")
        vps[k] = r.vec3(v, f"virtual_points.{k}")
    fapu_raw = r.get(d, "fapu", "")
    fapu = Fapu(**{k: r.number(r.get(fapu_raw, k, "fapu"), f"fapu.{k}", low=0.0, low_open=True) for k in FAPU_KINDS})
    groups_raw = r.get(d, "groups", "")
    if not isinstance(groups_raw, dict):
        raise r.fail("groups", "must be an object {name: [vertex ids]}")
    groups = {}
    for g, ids in groups_raw.items():
        if not isinstance(ids, list) or not all(isinstance(i, int) and not isinstance(i, bool) for i in ids):
            raise r.fail(f"groups.{g}", "must be a list of vertex ids")
        arr = np.unique(np.asarray(ids, dtype=np.int64))
        if len(arr) and (arr[0] < 0 or arr[-1] >= n):
            raise r.fail(f"groups.{g}", f"holds vertex ids outside 0..{n - 1}")
        groups[g] = arr
    muscles_raw = r.get(d, "muscles", "")
    if not isinstance(muscles_raw, list):
        raise r.fail("muscles", "must be a list")
    muscles = [_muscle(r, m, f"muscles[{i}]") for i, m in enumerate(muscles_raw)]
    eyes = {}
    for k, e in (r.get(d, "eyes", "", {}) or {}).items():
        p = f"eyes.{k}"
        eyes[k] = EyeRig(
            pivot=r.vec3(r.get(e, "pivot", p), f"{p}.pivot"),
            groups=r.str_list(r.get(e, "groups", p), f"{p}.groups"),
            pupil_group=r.string(r.get(e, "pupil_group", p), f"{p}.pupil_group"),
            lid_groups=r.str_list(r.get(e, "lid_groups", p, []), f"{p}.lid_groups"),
        )
    head = None
    if d.get("head") is not None:
        h = d["head"]
        head = HeadRig(
            pivot=r.vec3(r.get(h, "pivot", "head"), "head.pivot"),
            neck_group=r.string(h.get("neck_group"), "head.neck_group", allow_none=True),
            neck_falloff=r.number(r.get(h, "neck_falloff", "head"), "head.neck_falloff", low=0.0, low_open=True),
        )
    rig = Rig(
        face=r.string(r.get(d, "face", ""), "face"),
        n_vertices=n,
        feature_points=fps,
        virtual_points=vps,
        fapu=fapu,
        groups=groups,
        muscles=muscles,
        eyes=eyes,
        head=head,
        tongue_group=r.string(d.get("tongue_group"), "tongue_group", allow_none=True),
        version=SCHEMA_VERSION,
    )
    check_rig(rig, where)
    return rig


def check_rig(rig: Rig, where: str = "rig") -> None:
    """Cross-field checks: unique names, groups and points that exist, control points not excluded."""
    r = _Reader(where)
    seen: set[str] = set()
    known_points = set(rig.feature_points) | set(rig.virtual_points)
    for i, m in enumerate(rig.muscles):
        p = f"muscles[{i}]"
        if m.name in seen:
            raise r.fail(f"{p}.name", f"{m.name!r} is used by an earlier muscle")
        seen.add(m.name)
        groups = set(m.rules.groups())
        if isinstance(m, OrbicularMuscle):
            groups |= {g for g in (m.half_group, m.blend_group) if g} | set(m.inner_groups)
        for g in sorted(groups):
            if g not in rig.groups:
                raise r.fail(f"{p}.rules", f"group {g!r} is not one of this rig's groups")
        points = [m.point] if isinstance(m, ParallelMuscle) else [c.point for c in m.controls + m.inner]
        for fp_id in points:
            if fp_id not in rig.feature_points:
                raise r.fail(p, f"control point {fp_id} has no vertex on this face")
        # a parallel muscle must move its own point fully; an orbicular half may leave a shared corner to its twin
        for fp_id in points if isinstance(m, ParallelMuscle) else []:
            v = rig.feature_points[fp_id]
            for g in list(m.rules.exclude) + [g for g, f in m.rules.attenuate.items() if f < 1]:
                if v in set(rig.groups[g].tolist()):
                    raise r.fail(f"{p}.rules", f"group {g!r} holds the muscle's own control point {fp_id}")
    for k, e in rig.eyes.items():
        for g in e.groups + [e.pupil_group] + e.lid_groups:
            if g not in rig.groups:
                raise r.fail(f"eyes.{k}", f"group {g!r} is not one of this rig's groups")
    if rig.head and rig.head.neck_group and rig.head.neck_group not in rig.groups:
        raise r.fail("head.neck_group", f"group {rig.head.neck_group!r} is not one of this rig's groups")
    if rig.tongue_group and rig.tongue_group not in rig.groups:
        raise r.fail("tongue_group", f"group {rig.tongue_group!r} is not one of this rig's groups")
    del known_points


def load_rig(path: "str | os.PathLike[str]") -> Rig:
    """Read and validate a rig file; RigError names the file and the field."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RigError(f"{p}: no such rig file") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise RigError(f"{p}:{e.lineno}:{e.colno}: not valid JSON ({e.msg})") from None
    return rig_from_dict(data, str(p))


def save_rig(rig: Rig, path: "str | os.PathLike[str]") -> None:
    """Write the rig as JSON, atomically. Groups go one per line so diffs of a tuned rig stay readable."""
    check_rig(rig, str(path))
    d = rig.to_dict()
    groups = d.pop("groups")
    muscles = d.pop("muscles")
    body = json.dumps(d, indent=1)[:-2]
    gl = ",\n".join(f'  {json.dumps(k)}: {json.dumps(v)}' for k, v in groups.items())
    ml = ",\n".join(f"  {json.dumps(m)}" for m in muscles)
    atomic_write(path, f'{body},\n "groups": {{\n{gl}\n }},\n "muscles": [\n{ml}\n ]\n}}\n')


def face_file_of(rig: Rig, rig_path: "str | os.PathLike[str]") -> Path:
    """The face file a rig file points at: its ``face`` field, relative to the rig's folder."""
    ref = Path(rig.face)
    return ref if ref.is_absolute() else Path(rig_path).parent / ref


def load_face_and_rig(path: "str | os.PathLike[str] | None" = None):
    """(face, rig) for ``--face``: a rig file and the face it points at, a bare face file (.npz, rig built
    from the default layout), or the default face and rig when ``path`` is None."""
    from muscles.face import DEFAULT_FACE_PATH, load_face  # noqa: PLC0415

    if path is None:
        face = load_face()
        rig = default_rig() if DEFAULT_RIG_PATH.is_file() else None
        if rig is None or rig.n_vertices != face.n_vertices:
            import warnings  # noqa: PLC0415

            if rig is not None:
                warnings.warn(f"{DEFAULT_RIG_PATH} is older than the default face; using a rig built from the face "
                              "(regenerate it with: python -m muscles.rig)", stacklevel=2)  # fmt: skip
            rig = build_rig(face, face_ref=os.path.relpath(DEFAULT_FACE_PATH, DEFAULT_RIG_PATH.parent))
        return face, rig
    p = Path(path)
    if p.suffix.lower() == ".npz":
        face = load_face(p)
        return face, build_rig(face, face_ref=p.name)
    rig = load_rig(p)
    face = load_face(face_file_of(rig, p))
    if face.n_vertices != rig.n_vertices:
        raise RigError(f"{p}: the rig is for {rig.n_vertices} vertices, its face {rig.face} has {face.n_vertices}")
    return face, rig


def default_rig() -> Rig:
    """The committed rig of the default face (assets/rigs/default.json)."""
    return load_rig(DEFAULT_RIG_PATH)


# ---------------------------------------------------------------------------------------------- building
EYE_GROUPS = ("eyeball_l", "eyeball_r", "iris_l", "iris_r", "pupil_l", "pupil_r")
_SKIN_EXCLUDE = list(RIGID_GROUPS) + ["tongue"]


def _p(name, point, size, unit, faps, family=None, hinge=None, **rules) -> dict:
    return {"type": "parallel", "name": name, "point": point, "size": size, "unit": unit, "faps": faps,
            "family": family, "hinge": hinge, "rules": rules}  # fmt: skip


def _mouth(half: str) -> dict:
    up = half == "upper"
    outer = (["8.4", "8.6", "8.1", "8.5", "8.3"] if up else ["8.4", "8.8", "8.2", "8.7", "8.3"])
    inner = (["2.5", "2.7", "2.2", "2.6", "2.4"] if up else ["2.5", "2.9", "2.3", "2.8", "2.4"])
    return {
        "type": "orbicular", "name": f"mouth_{half}", "fit": ["8.1", "8.2", "8.3", "8.4", "8.5", "8.6", "8.7", "8.8"],
        "half": half, "half_group": "upper_lip" if up else "lower_lip", "controls": outer, "inner": inner,
        "blend_group": "upper_lip" if up else "lower_lip", "inner_groups": ["mouth_interior"],
        "outer_ratio": 3.2, "depth": 0.75, "unit": "MW",
        "rules": {"exclude": _SKIN_EXCLUDE + ["lower_lip" if up else "upper_lip"] + ([] if up else ["nose"]),
                  "attenuate": {"nose": 0.25} if up else {}},
    }  # fmt: skip


def _eye(side: str, half: str) -> dict:
    s = side
    corners = ("3.11", "3.7") if s == "l" else ("3.12", "3.8")  # (inner-or-outer, ...) order does not matter
    lid = {"l": {"upper": "3.1", "lower": "3.3"}, "r": {"upper": "3.2", "lower": "3.4"}}[s][half]
    other = "lower" if half == "upper" else "upper"
    return {
        "type": "orbicular", "name": f"eyelid_{half}_{s}",
        "fit": list(corners) + [{"l": "3.1", "r": "3.2"}[s], {"l": "3.3", "r": "3.4"}[s]],
        "half": half, "half_group": f"eyelid_{half}_{s}", "controls": [corners[0], lid, corners[1]],
        "outer_ratio": 3.0 if half == "upper" else 2.5, "depth": 0.6, "unit": "ES", "param": "angle",
        "fit_mode": "axes",
        "rules": {"exclude": _SKIN_EXCLUDE + [f"eyelid_{other}_{s}", f"brow_{s}"]},
    }  # fmt: skip


#: The default muscle layout. Sizes are fractions of the FAPU distance named by ``unit`` (ES0, MW0, ...);
#: for orbicular muscles ``depth`` is a fraction of the fitted semi-axis a. Points, FAPs and rules are the
#: project's own choices (docs/muscles.md explains each).
LAYOUT: tuple[dict, ...] = (
    _p("jaw", "2.1", 0.45, "MW", [3, 14, 15], hinge="jaw", follow=["jaw", "chin", "lower_lip", "teeth_lower", "tongue"],
       exclude=["upper_lip", "nose", "teeth_upper", *EYE_GROUPS, "brow_l", "brow_r", "forehead", "ear_l", "ear_r",
                "eyelid_upper_l", "eyelid_upper_r", "eyelid_lower_l", "eyelid_lower_r"],
       fade={"upper_lip": 0.12, "nose": 0.15}, hold={p: [0.5, 0.22] for p in ("8.3", "8.4", "2.4", "2.5")}),
    _p("chin", "2.10", 0.40, "MW", [18], exclude=_SKIN_EXCLUDE + ["upper_lip", "nose"], attenuate={"lower_lip": 0.5}),
    _mouth("upper"),
    _mouth("lower"),
    _p("push_upper_lip", "2.2", 0.40, "MW", [17], exclude=_SKIN_EXCLUDE + ["lower_lip", "jaw", "chin"],
       attenuate={"nose": 0.2}),
    _p("push_lower_lip", "2.3", 0.40, "MW", [16], exclude=_SKIN_EXCLUDE + ["upper_lip", "nose"]),
    _eye("l", "upper"), _eye("l", "lower"), _eye("r", "upper"), _eye("r", "lower"),
    *(
        _p(f"brow_{s}_{part}", pt, 0.40, "ES", faps, family=f"brow_{s}",
           exclude=_SKIN_EXCLUDE + [f"eyelid_upper_{s}", f"eyelid_lower_{s}"], fade={f"eyelid_upper_{s}": 0.18})
        for s, pts in (("l", ("4.1", "4.3", "4.5")), ("r", ("4.2", "4.4", "4.6")))
        for part, pt, faps in zip(("inner", "middle", "outer"), pts,
                                  ([31, 37], [33], [35]) if s == "l" else ([32, 38], [34], [36]))
    ),
    *(
        _p(f"cheek_{s}_{what}", pt, size, "ES", faps,
           exclude=_SKIN_EXCLUDE + ["upper_lip", "lower_lip", f"eyelid_upper_{s}", f"brow_{s}"],
           fade={f"eyelid_upper_{s}": 0.15, f"eyelid_lower_{s}": 0.12}, attenuate={"nose": 0.3})
        for s, puff, lift in (("l", ("5.1", [39]), ("5.3", [41])), ("r", ("5.2", [40]), ("5.4", [42])))
        for what, (pt, faps), size in (("puff", puff, 0.32), ("lift", lift, 0.28))
    ),
    _p("nostril_l", "9.1", 0.35, "ENS", [61], exclude=_SKIN_EXCLUDE + ["upper_lip", "lower_lip"]),
    _p("nostril_r", "9.2", 0.35, "ENS", [62], exclude=_SKIN_EXCLUDE + ["upper_lip", "lower_lip"]),
    _p("nose_tip", "9.3", 0.45, "ENS", [63, 64], exclude=_SKIN_EXCLUDE + ["lower_lip"],
       attenuate={"upper_lip": 0.3}),
    _p("ear_l", "10.1", 0.15, "ES", [65, 67], follow=["ear_l"], exclude=_SKIN_EXCLUDE),
    _p("ear_r", "10.2", 0.15, "ES", [66, 68], follow=["ear_r"], exclude=_SKIN_EXCLUDE),
    _p("tongue_tip", "6.1", 0.45, "MW", [43, 44, 45], only=["tongue"]),
    _p("tongue_body", "6.2", 0.45, "MW", [46], only=["tongue"]),
)


def _fapu0(fapu: Fapu, unit: str) -> float:
    return float(fapu[unit]) * 1024.0


def _face_groups(face) -> dict[str, np.ndarray]:
    return {k: np.asarray(v, dtype=np.int64) for k, v in face.groups.items()}


def _filter_rules(rules: dict, groups: dict, scale: float) -> Rules:
    """Rules restricted to the groups the face has (a face without ears simply has no ear rule);
    fade distances are fractions of the muscle's FAPU distance and become mm with ``scale``."""
    return Rules(
        exclude=[g for g in rules.get("exclude", []) if g in groups],
        attenuate={g: f for g, f in rules.get("attenuate", {}).items() if g in groups},
        follow=[g for g in rules.get("follow", []) if g in groups],
        only=[g for g in rules.get("only", []) if g in groups],
        fade={g: f * scale for g, f in rules.get("fade", {}).items() if g in groups},
        hold={k: [f, r * scale] for k, (f, r) in rules.get("hold", {}).items()},
    )


def fit_axes(corner_a: np.ndarray, corner_b: np.ndarray, top: np.ndarray, bottom: np.ndarray):
    """An ellipse from its two ends and two mid points (an eye's corners and lid centres): (centre, a, b, frame).

    The a-axis runs from ``corner_a`` to ``corner_b`` (towards +x), the normal is the +z direction made
    perpendicular to it; robust where the four points do not lie in one plane, as on a curved eye.
    """
    u = corner_b - corner_a
    a = float(np.linalg.norm(u)) / 2
    u = u / (2 * a)
    n = np.array([0.0, 0.0, 1.0]) - u[2] * u
    n /= np.linalg.norm(n)
    v = np.cross(n, u)
    mid = (corner_a + corner_b) / 2
    centre = mid + float(((top + bottom) / 2 - mid) @ v) * v
    b = abs(float((top - bottom) @ v)) / 2
    if not (a > 0 and b > 0):
        raise ValueError("degenerate ellipse: the corners or the mid points coincide")
    return centre, a, b, np.vstack([u, v, n])


def _orbicular_from_spec(spec: dict, positions: dict[str, np.ndarray], fapu: Fapu, groups: dict) -> OrbicularMuscle:
    pts3 = np.array([positions[i] for i in spec["fit"]])
    if spec.get("fit_mode") == "axes":
        centre, a, b, frame = fit_axes(*pts3[:4])
        angle = 0.0
    else:
        frame = plane_frame(pts3)
        c0 = pts3.mean(axis=0)
        local = to_frame(pts3, c0, frame)
        centre2, a, b, angle = fit_ellipse(local[:, :2], angle=spec.get("angle", 0.0))
        centre = c0 + centre2[0] * frame[0] + centre2[1] * frame[1]

    def ctl(points: list[str], role: str) -> list[Control]:
        out = []
        for fp_id in points:
            wanted = _ORBICULAR_FAPS.get(spec["name"], {}).get(role, set())
            faps = [f.number for f in _faps_at(fp_id) if f.number in wanted]
            out.append(Control(fp_id, faps))
        return out

    return OrbicularMuscle(
        name=spec["name"], centre=centre, a=a, b=b, angle=angle, frame=frame,
        outer_ratio=spec["outer_ratio"], depth=spec["depth"] * a, controls=ctl(spec["controls"], "outer"),
        half=spec["half"], half_group=spec.get("half_group") if spec.get("half_group") in groups else None,
        inner=ctl(spec.get("inner", []), "inner"),
        blend_group=spec.get("blend_group") if spec.get("blend_group") in groups else None,
        inner_groups=[g for g in spec.get("inner_groups", []) if g in groups],
        rules=_filter_rules(spec["rules"], groups, _fapu0(fapu, spec["unit"])), unit=spec["unit"],
        param=spec.get("param", "x"),
    )  # fmt: skip


def _faps_at(fp_id: str):
    from codec.faps import FAPS  # noqa: PLC0415

    return [f for f in FAPS if f.feature_point == fp_id]


#: Which FAPs each orbicular muscle of the layout drives, by contour.
_ORBICULAR_FAPS: dict[str, dict[str, set[int]]] = {
    "mouth_upper": {"outer": {51, 53, 54, 55, 56, 59, 60}, "inner": {4, 6, 7, 8, 9, 12, 13}},
    "mouth_lower": {"outer": {52, 53, 54, 57, 58, 59, 60}, "inner": {5, 6, 7, 10, 11, 12, 13}},
    "eyelid_upper_l": {"outer": {19}, "inner": set()},
    "eyelid_lower_l": {"outer": {21}, "inner": set()},
    "eyelid_upper_r": {"outer": {20}, "inner": set()},
    "eyelid_lower_r": {"outer": {22}, "inner": set()},
}


def build_rig(face, template: Rig | None = None, face_ref: str | None = None) -> Rig:
    """Derive a whole rig from a face's feature points: FAPU, muscle layout, radii and fitted ellipses.

    Without a template the default `LAYOUT` is used. With a template (a tuned rig of another face), its
    muscles, FAPs and rules are kept and their sizes carried over in proportion to the two faces' FAPU,
    while the control ellipses are refitted to this face's feature points. Muscles whose points the face
    lacks are left out; the deformer reports their FAPs as unsupported.
    """
    positions = face.fp_positions()
    try:
        fapu = Fapu.from_feature_points(positions)
    except FapuError as e:
        raise RigError(f"face {face.name!r}: {e}") from None
    groups = _face_groups(face)
    on_vertex = set(face.feature_points)
    muscles: list[Muscle] = []
    specs = _template_specs(template) if template is not None else LAYOUT
    for spec in specs:
        need = [spec["point"]] if spec["type"] == "parallel" else list(
            dict.fromkeys(spec["fit"] + spec["controls"] + spec.get("inner", [])))
        if any(p not in on_vertex for p in need):
            continue
        if spec["type"] == "parallel":
            scale = _fapu0(fapu, spec["unit"])
            muscles.append(ParallelMuscle(
                name=spec["name"], point=spec["point"], radius=spec["size"] * scale, faps=list(spec["faps"]),
                rules=_filter_rules(spec["rules"], groups, scale), unit=spec["unit"], family=spec.get("family"),
                hinge=_hinge(spec, face, template),
            ))  # fmt: skip
        else:
            try:
                m = _orbicular_from_spec(spec, positions, fapu, groups)
            except ValueError:
                continue  # the points do not make an ellipse on this face: its FAPs become unsupported
            if template is not None and "faps_by_point" in spec:
                by_point = spec["faps_by_point"]
                m.controls = [Control(c.point, by_point.get(("outer", c.point), c.faps)) for c in m.controls]
                m.inner = [Control(c.point, by_point.get(("inner", c.point), c.faps)) for c in m.inner]
            muscles.append(m)
    eyes = {}
    for s in ("l", "r"):
        pivot = face.pivots.get(f"eye_{s}")
        gs = [g for g in (f"eyeball_{s}", f"iris_{s}", f"pupil_{s}") if g in groups and len(groups[g])]
        if pivot is not None and f"pupil_{s}" in gs:
            lids = [g for g in (f"eyelid_upper_{s}", f"eyelid_lower_{s}") if g in groups]
            eyes[f"eye_{s}"] = EyeRig(np.asarray(pivot, dtype=np.float64), gs, f"pupil_{s}", lids)
    head = None
    if "7.1" in positions:
        falloff = 0.9 * _fapu0(fapu, "ES") if template is None or template.head is None else (
            template.head.neck_falloff * _fapu0(fapu, "ES") / _fapu0(template.fapu, "ES"))
        head = HeadRig(positions["7.1"], "neck" if "neck" in groups else None, falloff)
    rig = Rig(
        face=face_ref or face.name,
        n_vertices=face.n_vertices,
        feature_points=dict(face.feature_points),
        virtual_points={k: np.asarray(v, dtype=np.float64) for k, v in face.virtual_points.items()},
        fapu=fapu,
        groups=groups,
        muscles=muscles,
        eyes=eyes,
        head=head,
        tongue_group="tongue" if "tongue" in groups and len(groups["tongue"]) else None,
    )
    check_rig(rig, f"rig built for face {face.name!r}")
    return rig


def _hinge(spec: dict, face, template: Rig | None) -> np.ndarray | None:
    """The jaw muscle turns on the face's jaw pivot (when the face has one)."""
    if spec.get("hinge") and spec["hinge"] in face.pivots:
        return np.asarray(face.pivots[spec["hinge"]], dtype=np.float64)
    return None


def _template_specs(template: Rig) -> list[dict]:
    """A tuned rig turned back into layout specs: sizes relative to its own FAPU, so they carry over."""
    specs = []
    for m in template.muscles:
        unit0 = _fapu0(template.fapu, m.unit)
        rules = m.rules.to_dict()
        rules["fade"] = {g: v / unit0 for g, v in rules["fade"].items()}
        rules["hold"] = {k: [f, v / unit0] for k, (f, v) in rules["hold"].items()}
        if isinstance(m, ParallelMuscle):
            specs.append({"type": "parallel", "name": m.name, "point": m.point, "size": m.radius / unit0,
                          "unit": m.unit, "faps": list(m.faps), "family": m.family, "rules": rules,
                          "hinge": "jaw" if m.hinge is not None else None})
        else:
            points = [c.point for c in m.controls]
            inner = [c.point for c in m.inner]
            specs.append({
                "type": "orbicular", "name": m.name, "fit": _fit_points(m.name, points + inner),
                "half": m.half, "half_group": m.half_group, "controls": points, "inner": inner,
                "blend_group": m.blend_group, "inner_groups": list(m.inner_groups), "outer_ratio": m.outer_ratio,
                "depth": m.depth / m.a, "unit": m.unit, "rules": rules, "param": m.param,
                "fit_mode": _layout_value(m.name, "fit_mode"),
                "faps_by_point": {**{("outer", c.point): list(c.faps) for c in m.controls},
                                  **{("inner", c.point): list(c.faps) for c in m.inner}},
            })  # fmt: skip
    return specs


def _layout_value(name: str, key: str):
    for spec in LAYOUT:
        if spec["name"] == name:
            return spec.get(key)
    return None


def _fit_points(name: str, fallback: list[str]) -> list[str]:
    for spec in LAYOUT:
        if spec["name"] == name and spec["type"] == "orbicular":
            return list(spec["fit"])
    return fallback


def fap_label(number: int) -> str:
    return f"{number} {fap(number).name}"


def main(argv: list[str] | None = None) -> int:
    """Regenerate a rig from a face file: ``python -m muscles.rig [FACE.npz [OUT.json]]``."""
    import sys  # noqa: PLC0415

    from muscles.face import DEFAULT_FACE_PATH, load_face  # noqa: PLC0415

    args = sys.argv[1:] if argv is None else argv
    face_path = Path(args[0]) if args else DEFAULT_FACE_PATH
    out = Path(args[1]) if len(args) > 1 else DEFAULT_RIG_PATH
    out.parent.mkdir(parents=True, exist_ok=True)
    ref = os.path.relpath(face_path.resolve(), out.parent.resolve())  # rig.face is relative to the rig's folder
    rig = build_rig(load_face(face_path), face_ref=ref)
    save_rig(rig, out)
    print(f"wrote {out}: {len(rig.muscles)} muscles, {len(rig.groups)} groups, {rig.n_vertices} vertices")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
