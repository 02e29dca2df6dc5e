"""The rig file: validation of every field (errors name the file and the field path) and atomic save."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from codec.atomic import atomic_write
from codec.faps import N_FAPS, fap
from codec.fapu import Fapu
from codec.fdp import FEATURE_POINT_IDS
from muscles.rig import (
    DEFAULT_RIG_PATH,
    FAPU_KINDS,
    RIG_FILE,
    SCHEMA_VERSION,
    Control,
    EyeRig,
    HeadRig,
    Muscle,
    OrbicularMuscle,
    ParallelMuscle,
    Rig,
    RigError,
    Rules,
)
from muscles.versioned import read_json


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
    unknown = set(d) - {"exclude", "attenuate", "follow", "only", "fade", "hold", "midline"}
    if unknown:
        raise r.fail(path, f"unknown rule(s) {', '.join(sorted(unknown))} (exclude, attenuate, follow, only, fade, "
                     "hold, midline)")  # fmt: skip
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
        midline=r.number(d.get("midline", 0.0), f"{path}.midline", low=0.0),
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
    RIG_FILE.check(d, where, RigError)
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
        fold_free=_fold_free(r, d.get("fold_free")),
        attached=_attached(r, d.get("attached")),
    )
    check_rig(rig, where)
    return rig


def _attached(r: _Reader, v: Any) -> dict[str, str]:
    """The optional ``attached`` field: {rider group: anchor group} (that both exist: `check_rig`)."""
    if v is None:
        return {}
    if not isinstance(v, dict) or not all(isinstance(k, str) and isinstance(g, str) for k, g in v.items()):
        raise r.fail("attached", "must be an object {rider group: anchor group}")
    return dict(v)


def _fold_free(r: _Reader, v: Any) -> dict[int, tuple[int, int]]:
    """The optional ``fold_free`` field: {FAP name: [lo, hi]} in FAP units (range checks in `check_rig`)."""
    if v is None:
        return {}
    if not isinstance(v, dict):
        raise r.fail("fold_free", f"must be an object {{FAP name: [lo, hi]}}, got {type(v).__name__}")
    out = {}
    for name, span in v.items():
        path = f"fold_free.{name}"
        try:
            f = fap(name)
        except KeyError:
            raise r.fail(path, f"{name!r} is not a FAP name") from None
        if f.is_high_level or f.name != name:
            raise r.fail(path, f"must be a low-level FAP's name, got {name!r}")
        ok = isinstance(span, list) and len(span) == 2 and all(
            isinstance(x, int) and not isinstance(x, bool) for x in span)
        if not ok:
            raise r.fail(path, f"must be [lo, hi], two whole numbers in FAP units, got {span!r}")
        out[f.number] = (span[0], span[1])
    return out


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
    for rider, anchor in rig.attached.items():
        for g in (rider, anchor):
            if g not in rig.groups:
                raise r.fail(f"attached.{rider}", f"group {g!r} is not one of this rig's groups")
    if rig.tongue_group and rig.tongue_group not in rig.groups:
        raise r.fail("tongue_group", f"group {rig.tongue_group!r} is not one of this rig's groups")
    for n, (lo, hi) in rig.fold_free.items():
        f = fap(n)
        a, b = f.accepted_range
        if not a <= lo <= 0 <= hi <= b:
            raise r.fail(f"fold_free.{f.name}", f"must satisfy {a} <= lo <= 0 <= hi <= {b} "
                         f"(the range the program accepts), got [{lo}, {hi}]")  # fmt: skip
    del known_points


def load_rig(path: "str | os.PathLike[str]") -> Rig:
    """Read and validate a rig file; RigError names the file and the field."""
    return rig_from_dict(read_json(path, RigError, "rig file"), str(path))


def save_rig(rig: Rig, path: "str | os.PathLike[str]") -> None:
    """Write the rig as JSON, atomically. Groups go one per line so diffs of a tuned rig stay readable."""
    check_rig(rig, str(path))
    d = rig.to_dict()
    groups = d.pop("groups")
    muscles = d.pop("muscles")
    fold_free = d.pop("fold_free")
    body = json.dumps(d, indent=1)[:-2]
    gl = ",\n".join(f'  {json.dumps(k)}: {json.dumps(v)}' for k, v in groups.items())
    fl = ",\n".join(f'  {json.dumps(k)}: {json.dumps(v)}' for k, v in fold_free.items())
    ml = ",\n".join(f"  {json.dumps(m)}" for m in muscles)
    fold = f'\n "fold_free": {{\n{fl}\n }},' if fold_free else ' "fold_free": {},'
    atomic_write(path, f'{body},{fold}\n "groups": {{\n{gl}\n }},\n "muscles": [\n{ml}\n ]\n}}\n')


def face_file_of(rig: Rig, rig_path: "str | os.PathLike[str]") -> Path:
    """The face file a rig file points at: its ``face`` field, relative to the rig's folder."""
    ref = Path(rig.face)
    return ref if ref.is_absolute() else Path(rig_path).parent / ref


def default_rig() -> Rig:
    """The committed rig of the default face (assets/rigs/default.json)."""
    return load_rig(DEFAULT_RIG_PATH)
