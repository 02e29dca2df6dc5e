"""Deriving a rig from a face: the muscle layout table (`LAYOUT`, sizes in FAPU) and `build_rig`.

`python -m muscles.rig_build [FACE.npz [OUT.json]]` regenerates a rig (by default the committed default rig).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from codec.atomic import atomic_write
from codec.faps import FAPS, fap
from codec.fapu import Fapu, FapuError
from muscles.model import fit_ellipse, plane_frame, to_frame
from muscles.rig import (
    DEFAULT_RIG_PATH,
    RIGID_GROUPS,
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
from muscles.rig_file import check_rig, default_rig, face_file_of, load_rig, save_rig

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
        "outer_ratio": 4.8, "depth": 0.75, "unit": "MW",  # 3.2 folded the skin above raised corners (joy)
        "rules": {"exclude": _SKIN_EXCLUDE + ["lower_lip" if up else "upper_lip"] + ([] if up else ["nose"]),
                  "attenuate": {"nose": 0.25} if up else {}},
    }  # fmt: skip


#: How far beyond its margin (× ES0) a lid's ring reaches: the upper lid's over its lid to the crease, the lower
#: lid's over its lid. On the built-in face these are the outer ratios `LID_RATIO` (from 3.3 its closed upper
#: lids let the iris show); set in ES0, not as a ratio of the eye's height, they reach as far on a face whose
#: eye is lower in a taller lid (the ICT head: 3.95 and 2.98), where the scanned blink's lid skin moves up to
#: the crease (docs/muscles.md, "Fidelity"). A photo's lids keep `LID_RATIO` (`muscles.photo.rigging`).
LID_REACH = {"upper": 0.074, "lower": 0.0545}
LID_RATIO = {"upper": 3.2, "lower": 2.5}


def _eye(side: str, half: str) -> dict:
    s = side
    corners = ("3.11", "3.7") if s == "l" else ("3.12", "3.8")  # (inner-or-outer, ...) order does not matter
    lid = {"l": {"upper": "3.1", "lower": "3.3"}, "r": {"upper": "3.2", "lower": "3.4"}}[s][half]
    other = "lower" if half == "upper" else "upper"
    return {
        "type": "orbicular", "name": f"eyelid_{half}_{s}",
        "fit": list(corners) + [{"l": "3.1", "r": "3.2"}[s], {"l": "3.3", "r": "3.4"}[s]],
        "half": half, "half_group": f"eyelid_{half}_{s}", "controls": [corners[0], lid, corners[1]],
        "outer_reach": LID_REACH[half], "depth": 0.6, "unit": "ES", "param": "angle",
        "fit_mode": "axes",
        # the socket behind the eyeball stays (the built-in head's: a lid slides over the eye, not the socket)
        "rules": {"exclude": _SKIN_EXCLUDE + [f"eyelid_{other}_{s}", f"brow_{s}", f"eye_socket_{s}"]},
    }  # fmt: skip


#: Brows share the midline with their twins over ±0.13·ES0 (8 mm on the default face, whose brows start
#: 7 mm from it) and fade out towards the nose over 0.18·ES0, so the glabella and the nose bridge move less
#: than the brows (docs/muscles.md, "Brows"), and towards the upper lid over `BROW_LID_FADE`. Both were
#: 0.25 and 0.18: ICT-FaceKit's browInnerUp_L lifts the skin down to the lid crease and the glabella with
#: the brow (fit 0.543 → 0.513); shorter, lowered brows (anger) fold against the still lid and nose. The lid's
#: was 0.13 until the brows' falloff ran from their line (docs/muscles.md, "Brows"): a brow lowered along its
#: whole line then creased the ICT head's skin above the lid in anger (52.6° over one edge, 41.5° before);
#: 0.145 gives 40.6°.
BROW_MIDLINE = 0.20
BROW_NOSE_FADE = 0.18
BROW_LID_FADE = 0.145

#: The default muscle layout. Sizes are fractions of the FAPU distance named by ``unit`` (ES0, MW0, ...);
#: for orbicular muscles ``depth`` is a fraction of the fitted semi-axis a. Points, FAPs and rules are the
#: project's own choices (docs/muscles.md explains each).
LAYOUT: tuple[dict, ...] = (
    # with the face's jaw pivot the jaw turns on its hinge (muscles/jaw.py: fades and holds are for a face
    # without one, whose jaw is a translation)
    _p("jaw", "2.1", 0.45, "MW", [3, 14, 15], hinge="jaw",
       follow=["jaw", "chin", "lower_lip", "teeth_lower", "gums_lower", "tongue"],
       exclude=["upper_lip", "nose", "teeth_upper", *EYE_GROUPS, "brow_l", "brow_r", "forehead", "ear_l", "ear_r",
                "eyelid_upper_l", "eyelid_upper_r", "eyelid_lower_l", "eyelid_lower_r"],
       fade={"upper_lip": 0.12, "nose": 0.15}, hold={p: [0.5, 0.22] for p in ("8.3", "8.4", "2.4", "2.5")}),
    _p("chin", "2.10", 0.40, "MW", [18], exclude=_SKIN_EXCLUDE + ["upper_lip", "nose"], attenuate={"lower_lip": 0.5}),
    _mouth("upper"),
    _mouth("lower"),
    _p("push_upper_lip", "2.2", 0.40, "MW", [17], exclude=_SKIN_EXCLUDE),
    _p("push_lower_lip", "2.3", 0.40, "MW", [16], exclude=_SKIN_EXCLUDE),
    _eye("l", "upper"), _eye("l", "lower"), _eye("r", "upper"), _eye("r", "lower"),
    *(
        _p(f"brow_{s}_{part}", pt, 0.40, "ES", faps, family=f"brow_{s}",
           exclude=_SKIN_EXCLUDE + [f"eyelid_upper_{s}", f"eyelid_lower_{s}"],
           fade={f"eyelid_upper_{s}": BROW_LID_FADE, "nose": BROW_NOSE_FADE}, midline=BROW_MIDLINE)
        for s, pts in (("l", ("4.1", "4.3", "4.5")), ("r", ("4.2", "4.4", "4.6")))
        for part, pt, faps in zip(("inner", "middle", "outer"), pts,
                                  ([31, 37], [33], [35]) if s == "l" else ([32, 38], [34], [36]))
    ),
    *(
        _p(f"cheek_{s}_{what}", pt, size, "ES", faps,
           exclude=_SKIN_EXCLUDE + ["upper_lip", "lower_lip", f"eyelid_upper_{s}", f"brow_{s}"],
           fade={f"eyelid_upper_{s}": 0.15, **lid}, attenuate={"nose": 0.3})
        for s, puff, lift in (("l", ("5.1", [39]), ("5.3", [41])), ("r", ("5.2", [40]), ("5.4", [42])))
        # the lifted cheek pushes the lower lid up with it, fading out towards the eyeball (a fade to the lid
        # itself, 8 mm from 5.3, folded the skin between them from lift_cheek 82)
        for what, (pt, faps), size, lid in (("puff", puff, 0.32, {f"eyelid_lower_{s}": 0.12}),
                                            ("lift", lift, 0.28, {f"eyeball_{s}": 0.2}))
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
        midline=rules.get("midline", 0.0) * scale,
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

    outer = spec.get("outer_ratio")
    if "outer_reach" in spec:  # a reach beyond the ellipse (on it at the control points) in the muscle's unit
        outer = (1.0 + spec["outer_reach"] * _fapu0(fapu, spec["unit"]) / b) ** 2
    return OrbicularMuscle(
        name=spec["name"], centre=centre, a=a, b=b, angle=angle, frame=frame,
        outer_ratio=outer, depth=spec["depth"] * a, controls=ctl(spec["controls"], "outer"),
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


def build_rig(face, template: Rig | None = None, face_ref: str | None = None, fold_free: bool = False) -> Rig:
    """Derive a whole rig from a face's feature points: FAPU, muscle layout, radii and fitted ellipses.

    Without a template the default `LAYOUT` is used. With a template (a tuned rig of another face), its
    muscles, FAPs and rules are kept and their sizes carried over in proportion to the two faces' FAPU,
    while the control ellipses are refitted to this face's feature points. Muscles whose points the face
    lacks are left out; the deformer reports their FAPs as unsupported. With ``fold_free`` each FAP's
    fold-free range is measured by sweeping it (`muscles.faces.check`, a few seconds) and kept in the rig.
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
    if fold_free:
        from muscles.deform import Deformer  # noqa: PLC0415
        from muscles.faces.check import fold_free_ranges  # noqa: PLC0415

        rig.fold_free = fold_free_ranges(Deformer(face, rig))
    rig.attached = {f"lashes_{h}_{s}": f"eyelid_{h}_{s}" for h in ("upper", "lower") for s in "lr"
                    if len(groups.get(f"lashes_{h}_{s}", ())) and f"eyelid_{h}_{s}" in groups}  # fmt: skip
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
        if "midline" in rules:
            rules["midline"] /= unit0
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
    """Regenerate a rig from a face file: ``python -m muscles.rig_build [FACE.npz [OUT.json]]``."""
    import sys  # noqa: PLC0415

    from muscles.faces.mesh import DEFAULT_FACE_PATH, load_face  # noqa: PLC0415

    args = sys.argv[1:] if argv is None else argv
    face_path = Path(args[0]) if args else DEFAULT_FACE_PATH
    out = Path(args[1]) if len(args) > 1 else DEFAULT_RIG_PATH
    out.parent.mkdir(parents=True, exist_ok=True)
    ref = os.path.relpath(face_path.resolve(), out.parent.resolve())  # rig.face is relative to the rig's folder
    rig = build_rig(load_face(face_path), face_ref=ref, fold_free=True)
    save_rig(rig, out)
    print(f"wrote {out}: {len(rig.muscles)} muscles, {len(rig.groups)} groups, {rig.n_vertices} vertices, "
          f"fold-free ranges of {len(rig.fold_free)} FAPs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())


def named_face_rig(face, name: str) -> Rig:
    """The rig of a downloadable face (``ict-facekit``), built from its points, with its fold-free ranges: the
    sweep (3 s on the ICT head) runs once and is cached beside the face, keyed by the rig, the ranges swept and
    the muscle code, so the editor's sliders span where this face holds together as they do on the built-in one.
    A read-only cache: the ranges are measured each time."""
    import hashlib  # noqa: PLC0415
    import json  # noqa: PLC0415

    from muscles.faces.fetch import KITS, cache_dir  # noqa: PLC0415

    rig = build_rig(face, face_ref=name)
    swept = [f.accepted_range for f in FAPS]  # the ends the sweep goes to (a decoder's range may widen one)
    h = hashlib.sha256(json.dumps([rig.to_dict(), swept], sort_keys=True).encode())
    for src in sorted(Path(__file__).resolve().parent.rglob("*.py")):
        h.update(src.read_bytes())
    path = cache_dir(KITS[name]) / f"{name}-{h.hexdigest()[:12]}.fold_free.json"
    try:
        rig.fold_free = {fap(k).number: (int(lo), int(hi)) for k, (lo, hi) in json.loads(path.read_text()).items()}
        return rig
    except (OSError, ValueError, KeyError, TypeError):
        pass
    from muscles.deform import Deformer  # noqa: PLC0415
    from muscles.faces.check import fold_free_ranges  # noqa: PLC0415

    rig.fold_free = fold_free_ranges(Deformer(face, rig))
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        for old in path.parent.glob(f"{name}-*.fold_free.json"):
            old.unlink()
        atomic_write(path, json.dumps({fap(n).name: list(r) for n, r in sorted(rig.fold_free.items())}).encode())
    except OSError:
        pass
    return rig


def load_face_and_rig(path: "str | os.PathLike[str] | None" = None):
    """(face, rig) for ``--face``: a rig file and the face it points at, a bare face file (.npz, rig built
    from the default layout), a downloadable face's name (``ict-facekit``, muscles.faces.fetch), or the
    default face and rig when ``path`` is None."""
    from muscles.faces.mesh import DEFAULT_FACE_PATH, load_face  # noqa: PLC0415

    if path is None:
        face = load_face()
        rig = default_rig() if DEFAULT_RIG_PATH.is_file() else None
        if rig is None or rig.n_vertices != face.n_vertices:
            import warnings  # noqa: PLC0415

            if rig is not None:
                warnings.warn(f"{DEFAULT_RIG_PATH} is older than the default face; using a rig built from the face "
                              "(regenerate it with: python -m muscles.rig_build)", stacklevel=2)  # fmt: skip
            rig = build_rig(face, face_ref=os.path.relpath(DEFAULT_FACE_PATH, DEFAULT_RIG_PATH.parent))
        return face, rig
    from muscles.faces.ict import named_face  # noqa: PLC0415

    face = named_face(path)  # a downloadable face by name ("ict-facekit"): the rig is built from its points
    if face is not None:
        return face, named_face_rig(face, str(path))
    p = Path(path)
    if p.suffix.lower() == ".npz":
        face = load_face(p)
        return face, build_rig(face, face_ref=p.name)
    rig = load_rig(p)
    face = named_face(rig.face) or load_face(face_file_of(rig, p))  # a tuned rig of a named face names it
    if face.n_vertices != rig.n_vertices:
        raise RigError(f"{p}: the rig is for {rig.n_vertices} vertices, its face {rig.face} has {face.n_vertices}")
    return face, rig
