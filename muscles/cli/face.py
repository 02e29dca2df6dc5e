"""The face commands of `fba`: ``face info``, ``pose`` and ``render``.

* ``fba face info [--json]``: vertices, feature points (vertex and coordinates, missing ones marked), FAPU,
  muscles and the FAPs this face cannot show (with the reason);
* ``fba face check [--json] [--no-sweep]``: flipped triangles, lids in the eyeballs and lips through each
  other in the library's poses, and each FAP's fold-free range (muscles.faces.check); exit status 1 when a
  defect is found;
* ``fba pose [--fap NAME=VALUE ...] [--viseme S1,S2,BLEND] [--expression S1,I1[,S2,I2]] OUT.(ply|obj|vtp)``:
  the deformed mesh for other tools, vertex order unchanged (no FAPs: the neutral face);
* ``fba render IN.(fap|fba) OUT.(mp4|folder) [--size WxH]``: a video or PNG frames, with a progress bar;
  ``fba render --pose joy OUT.png``: one pose; ``--pose neutral,joy,aa,...`` makes a labelled contact sheet;
  ``fba render --photo PHOTOFACE.json ...`` hands over to the photo renderer (muscles.photo.scene).

* ``fba face get ict-facekit``: the realistic head's files, downloaded once (or from ``$FBA_STUDIO_DATA``).

Every command that takes a face accepts ``--face RIG`` (a rig file, a bare face .npz, or ``ict-facekit``).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

from codec.atomic import atomic_output, atomic_write
from codec.faps import FAPS, fap
from codec.fdp import FEATURE_POINT_IDS
from codec.highlevel import EXPRESSIONS, VISEMES, expression, viseme
from muscles.cli.console import UsageError, check_output, detail, load_sequence, progress_bar, say, warn


def _face_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--face", metavar="RIG", help="rig file, face .npz, or ict-facekit, instead of the default face")


def _load(args: argparse.Namespace):
    from muscles.rig_build import load_face_and_rig  # noqa: PLC0415

    face, rig = load_face_and_rig(getattr(args, "face", None))
    detail(f"face {face.name!r}: {face.n_vertices} vertices, {len(rig.muscles)} muscles "
           f"({getattr(args, 'face', None) or 'the default face'})")  # fmt: skip
    return face, rig


# ------------------------------------------------------------------------------------------- face info
def face_report(face, rig, deformer) -> dict:
    """Everything `fba face info` prints, as plain data."""
    fps = {}
    for fp_id in FEATURE_POINT_IDS:
        if fp_id in rig.feature_points:
            v = rig.feature_points[fp_id]
            fps[fp_id] = {"vertex": int(v), "xyz": [round(float(x), 4) for x in face.points[v]]}
        elif fp_id in rig.virtual_points:
            fps[fp_id] = {"vertex": None, "xyz": [round(float(x), 4) for x in rig.virtual_points[fp_id]],
                          "virtual": True}  # fmt: skip
        else:
            fps[fp_id] = {"vertex": None, "xyz": None, "missing": face.missing.get(fp_id, "not on this face")}
    muscles = []
    for m in rig.muscles:
        entry = {"name": m.name, "type": m.kind, "faps": m.all_faps()}
        if m.kind == "parallel":
            entry.update(point=m.point, radius=round(m.radius, 3))
        else:
            entry.update(a=round(m.a, 3), b=round(m.b, 3), outer_ratio=m.outer_ratio,
                         controls=[c.point for c in m.controls + m.inner])  # fmt: skip
        muscles.append(entry)
    return {
        "face": face.name,
        "rig": rig.face,
        "vertices": face.n_vertices,
        "triangles": int(len(face.triangles)),
        "fapu": {k: rig.fapu[k] for k in ("ES", "ENS", "MNS", "MW", "IRISD", "AU")},
        "fapu0_mm": {k: rig.fapu[k] * 1024 for k in ("ES", "ENS", "MNS", "MW", "IRISD")},
        "feature_points": fps,
        "muscles": muscles,
        "supported_faps": sorted(deformer.supported_faps),
        "unsupported_faps": {str(n): {"name": fap(n).name, "reason": why}
                             for n, why in sorted(deformer.unsupported_faps.items())},  # fmt: skip
    }


def _cmd_face_info(args: argparse.Namespace) -> int:
    from muscles.deform import Deformer  # noqa: PLC0415

    face, rig = _load(args)
    rep = face_report(face, rig, Deformer(face, rig))
    if notice := _kit_licence(args):
        rep["licence"] = notice
    if args.json:
        print(json.dumps(rep, indent=1))
        return 0
    out = [f"face:       {rep['face']} ({rep['vertices']} vertices, {rep['triangles']} triangles)",
           "FAPU (mm per unit; AU in rad): " + ", ".join(f"{k} {v:.6g}" for k, v in rep["fapu"].items()),
           "FAPU0 (mm): " + ", ".join(f"{k}0 {v:.2f}" for k, v in rep["fapu0_mm"].items()),
           "feature points:"]  # fmt: skip
    for fp_id, e in rep["feature_points"].items():
        if e.get("missing"):
            out.append(f"  {fp_id:6s} missing: {e['missing']}")
        else:
            where = "virtual" if e.get("virtual") else f"vertex {e['vertex']}"
            out.append(f"  {fp_id:6s} {where:14s} ({e['xyz'][0]:8.2f} {e['xyz'][1]:8.2f} {e['xyz'][2]:8.2f})")
    out.append(f"muscles: {len(rep['muscles'])}")
    for m in rep["muscles"]:
        size = f"point {m['point']}, R {m['radius']} mm" if m["type"] == "parallel" else (
            f"ellipse a {m['a']} b {m['b']} mm, R {m['outer_ratio']}")
        out.append(f"  {m['name']:18s} {m['type']:9s} {size}; FAPs {', '.join(map(str, m['faps']))}")
    un = rep["unsupported_faps"]
    out.append(f"supported FAPs: {len(rep['supported_faps'])} of 66 low-level")
    out.append("unsupported FAPs: " + ("none" if not un else ""))
    for n, e in un.items():
        out.append(f"  {n:>2s} {e['name']}: {e['reason']}")
    if "licence" in rep:
        out += ["", "licence of the face:", rep["licence"]]
    print("\n".join(out))
    return 0


def _cmd_face_check(args: argparse.Namespace) -> int:
    from muscles.deform import Deformer  # noqa: PLC0415
    from muscles.faces.check import check_face, format_report  # noqa: PLC0415

    face, rig = _load(args)
    rep = check_face(Deformer(face, rig), sweep=not args.no_sweep)
    print(json.dumps(rep, indent=1, ensure_ascii=False) if args.json else format_report(rep))
    return 0 if rep["ok"] else 1


def _kit_licence(args: argparse.Namespace) -> str:
    """The licence notice of a downloadable face named by ``--face`` (empty for other faces)."""
    from muscles.faces.fetch import KITS, licence_text, local_files  # noqa: PLC0415

    kit = KITS.get(str(getattr(args, "face", None)))
    paths = local_files(kit, (kit.licence_file,)) if kit else None
    return f"{kit.title}\n{licence_text(kit, paths)}" if paths else ""


# ------------------------------------------------------------------------------------------- face get
def _cmd_face_get(args: argparse.Namespace) -> int:
    from muscles.faces.fetch import KITS, FetchError, data_dir, fetch, licence_text  # noqa: PLC0415

    kit = KITS.get(args.name)
    if kit is None:
        raise FetchError(f"no downloadable face named {args.name!r} (there is: {', '.join(KITS)})")
    bar = progress_bar(f"downloading {kit.name} (KiB)")
    shown = (lambda _name, done, total: bar(done // 1024, max(total, done) // 1024)) if bar else None
    paths, got = fetch(kit, progress=shown)
    if got:  # the kit's notice, on first download
        print(f"downloaded {', '.join(got)} to {data_dir(kit)}\n\n{kit.title}\n{licence_text(kit, paths)}\n")
    from muscles.faces.ict import named_face  # noqa: PLC0415

    face = named_face(kit.name)
    say(f"{kit.name}: ready ({face.n_vertices} vertices; files in {data_dir(kit)}); use it with --face {kit.name}")
    return 0


# ------------------------------------------------------------------------------------------- pose
def _int(text: str, option: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise UsageError(f"{option}: {what} {text.strip()!r} is not a whole number") from None


def _int_or_name(text: str, lookup, what: str) -> int:
    text = text.strip()
    if text.lstrip("-").isdigit():
        return int(text)
    try:
        return lookup(text).number
    except KeyError:
        raise UsageError(f"{what} {text!r}: not a number or a known name") from None


def parse_viseme(text: str) -> tuple[int, int, int]:
    """'S1,S2,BLEND' (numbers or names: 'aa,0,63' or '10,2,32')."""
    parts = text.split(",")
    if len(parts) != 3:
        raise UsageError(f"--viseme {text!r}: expected S1,S2,BLEND")
    s1, s2 = (_int_or_name(p, viseme, "viseme") for p in parts[:2])
    blend = _int(parts[2], f"--viseme {text!r}", "blend")
    if not (0 <= s1 <= 14 and 0 <= s2 <= 14 and 0 <= blend <= 63):
        raise UsageError(f"--viseme {text!r}: selects are 0..14, blend 0..63")
    return s1, s2, blend


def parse_expression(text: str) -> tuple[int, int, int, int]:
    """'S1,I1[,S2,I2]' (numbers or names: 'joy,63' or '1,40,6,20')."""
    parts = text.split(",")
    if len(parts) not in (2, 4):
        raise UsageError(f"--expression {text!r}: expected S1,I1 or S1,I1,S2,I2")
    vals = [_int_or_name(p, expression, "expression") if i % 2 == 0 else _int(p, f"--expression {text!r}", "intensity")
            for i, p in enumerate(parts)]
    if len(vals) == 2:
        vals += [0, 0]
    if not all(0 <= vals[i] <= 6 for i in (0, 2)) or not all(0 <= vals[i] <= 63 for i in (1, 3)):
        raise UsageError(f"--expression {text!r}: selects are 0..6, intensities 0..63")
    return tuple(vals)


def parse_fap_assignment(text: str) -> tuple[int, float]:
    """'open_jaw=300' or '3=300'."""
    if "=" not in text:
        raise UsageError(f"--fap {text!r}: expected NAME=VALUE")
    name, value = text.split("=", 1)
    try:
        f = fap(name.strip())
    except KeyError as e:
        raise UsageError(f"--fap {text!r}: {e.args[0] if e.args else 'no such FAP'}") from None
    if f.is_high_level:
        raise UsageError(f"--fap {text!r}: use --viseme / --expression for FAPs 1 and 2")
    try:
        v = float(value)
    except ValueError:
        raise UsageError(f"--fap {text!r}: {value!r} is not a number") from None
    if not np.isfinite(v):
        raise UsageError(f"--fap {text!r}: {value!r} is not a finite number")
    return f.number, v


def pose_vector(args: argparse.Namespace) -> np.ndarray:
    from muscles.resolve import resolve_pose  # noqa: PLC0415

    low = np.zeros(68)
    for a in args.fap or []:
        n, v = parse_fap_assignment(a)
        low[n - 1] = v
    vis = parse_viseme(args.viseme) if args.viseme else None
    expr = parse_expression(args.expression) if args.expression else None
    return resolve_pose(low, viseme=vis, expression=expr)


def mesh_bytes(points: np.ndarray, triangles: np.ndarray, colors: np.ndarray, fmt: str) -> bytes:
    """PLY (binary, with vertex colours) or OBJ text of a triangle mesh, vertices in the given order."""
    if fmt == "obj":
        lines = ["# FBA Studio pose", *(f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in points),
                 *(f"f {a + 1} {b + 1} {c + 1}" for a, b, c in triangles)]  # fmt: skip
        return ("\n".join(lines) + "\n").encode()
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment FBA Studio pose\n"
        f"element vertex {len(points)}\nproperty float x\nproperty float y\nproperty float z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        f"element face {len(triangles)}\nproperty list uchar int vertex_indices\nend_header\n"
    ).encode()
    vdt = np.dtype([("p", "<f4", 3), ("c", "u1", 3)])
    v = np.empty(len(points), vdt)
    v["p"], v["c"] = points, colors
    fdt = np.dtype([("n", "u1"), ("i", "<i4", 3)])
    f = np.empty(len(triangles), fdt)
    f["n"], f["i"] = 3, triangles
    return header + v.tobytes() + f.tobytes()


MESH_SUFFIXES = (".ply", ".obj", ".vtp")


def write_mesh(path: "str | os.PathLike[str]", face, points: np.ndarray) -> None:
    """Write the posed mesh as .ply, .obj or .vtp, atomically, with the user's normal file mode."""
    p = Path(path)
    ext = check_output(p, MESH_SUFFIXES, "a pose mesh").lstrip(".")
    if ext in ("ply", "obj"):
        atomic_write(p, mesh_bytes(points, face.triangles, face.colors, ext))
        return
    mesh = face.to_polydata()
    mesh.points = points
    with atomic_output(p, suffix=".tmp.vtp") as tmp:
        mesh.save(tmp)


def _cmd_pose(args: argparse.Namespace) -> int:
    from muscles.deform import Deformer  # noqa: PLC0415

    check_output(args.out, MESH_SUFFIXES, "a pose mesh")
    v = pose_vector(args)
    face, rig = _load(args)
    d = Deformer(face, rig)
    ignored = [n for n in np.nonzero(v)[0] + 1 if n >= 3 and n not in d.supported_faps]
    for n in ignored:
        warn(f"fba pose: warning: FAP {n} {fap(n).name} is not supported by this face: {d.unsupported_faps[n]}")
    write_mesh(args.out, face, d.deform(v))
    say(f"wrote {args.out}: {face.n_vertices} vertices, {len(face.triangles)} triangles")
    return 0


# ------------------------------------------------------------------------------------------- render
def named_pose(name: str) -> np.ndarray:
    """'neutral', an expression ('joy'), or a viseme ('aa', 'PP') at full intensity."""
    from muscles.resolve import resolve_pose  # noqa: PLC0415

    key = name.strip()
    if key.lower() == "neutral":
        return np.zeros(68)
    for e in EXPRESSIONS[1:]:
        if e.name == key.lower():
            return resolve_pose(expression=(e.number, 63, 0, 0))
    for vis in VISEMES[1:]:
        if vis.name.lower() == key.lower():
            return resolve_pose(viseme=(vis.number, 0, 63))
    names = ["neutral"] + [e.name for e in EXPRESSIONS[1:]] + [v.name for v in VISEMES[1:]]
    raise UsageError(f"--pose {name!r}: not a pose name ({', '.join(names)})")


def contact_sheet(face, deformer, names: list[str], size: tuple[int, int], columns: int) -> np.ndarray:
    """A grid of labelled poses, one tile per name, all shot by the same camera."""
    from muscles.render import BACKGROUND, FaceRenderer  # noqa: PLC0415

    tiles = []
    with FaceRenderer(face, size) as r:
        actor = r.plotter.add_text("", position="upper_left", font_size=12, color="white")
        for n in names:
            actor.SetText(2, n)
            tiles.append(r.render(deformer.deform(named_pose(n))))
    rows = []
    for i in range(0, len(tiles), columns):
        row = tiles[i : i + columns]
        blank = np.empty_like(tiles[0])
        blank[:] = np.round(np.array(BACKGROUND) * 255).astype(np.uint8)
        row += [blank] * (columns - len(row))
        rows.append(np.hstack(row))
    return np.vstack(rows)


def _usage(check, *a):
    """A muscles.render argument check whose failure is a usage error (exit 2)."""
    from muscles.render import RenderError  # noqa: PLC0415

    try:
        return check(*a)
    except RenderError as e:
        raise UsageError(str(e)) from None


def _cmd_render(args: argparse.Namespace) -> int:
    from muscles.render import DEFAULT_SIZE, output_kind, parse_size  # noqa: PLC0415

    if args.photo:
        from muscles.cli.photo import render_cli  # noqa: PLC0415

        args.output = args.paths[-1]
        return int(render_cli(args) or 0)
    size = _usage(parse_size, args.size) if args.size else DEFAULT_SIZE
    if args.pose:
        return _render_pose(args, size)
    if len(args.paths) != 2:
        raise UsageError("fba render takes IN.(fap|fba) and OUT.(mp4|folder), or --pose NAME OUT.png")
    from muscles.deform import Deformer  # noqa: PLC0415
    from muscles.render import check_output as check_render_output  # noqa: PLC0415
    from muscles.render import render_sequence  # noqa: PLC0415

    src, out = args.paths
    _usage(output_kind, out)
    check_render_output(out, args.overwrite)
    seq = load_sequence(src)
    face, rig = _load(args)
    d = Deformer(face, rig)
    sent = {int(i) + 1 for i in np.nonzero(seq.mask.any(axis=0))[0]} - {1, 2}
    for n in sorted(sent - d.supported_faps):
        warn(f"fba render: warning: {src} uses FAP {n} {fap(n).name}, which this face cannot show: "
             f"{d.unsupported_faps[n]}")  # fmt: skip
    label = "stdin" if src == "-" else Path(src).name
    ok = render_sequence(seq, d, out, size=size, progress=progress_bar(f"rendering {label}"), overwrite=args.overwrite)
    say(f"wrote {out}: {len(seq)} frames at {float(seq.fps):g} fps, {size[0]}x{size[1]}" if ok else "cancelled")
    return 0


def _render_pose(args: argparse.Namespace, size: tuple[int, int]) -> int:
    from muscles.deform import Deformer  # noqa: PLC0415
    from muscles.render import write_png  # noqa: PLC0415

    if len(args.paths) != 1:
        raise UsageError("fba render --pose NAME takes one output path (OUT.png)")
    out = args.paths[0]
    check_output(out, (".png",), "a pose")
    names = [n for n in args.pose.split(",") if n.strip()]
    for n in names:
        named_pose(n)  # check every name before rendering anything
    face, rig = _load(args)
    img = contact_sheet(face, Deformer(face, rig), names, size, args.columns or min(len(names), 7))
    write_png(out, img)
    say(f"wrote {out} ({img.shape[1]}x{img.shape[0]}, {len(names)} pose{'s' if len(names) > 1 else ''})")
    return 0


# ------------------------------------------------------------------------------------------- registration
def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("face", help="faces and their rigs: info (and calibrate, import when available)")
    face_sub = p.add_subparsers(dest="face_command", metavar="FACE_COMMAND")
    face_sub.required = True
    q = face_sub.add_parser("info", help="vertices, feature points, FAPU, muscles and unsupported FAPs of a face")
    q.add_argument("--json", action="store_true", help="print the report as JSON")
    _face_arg(q)
    q.set_defaults(func=_cmd_face_info)
    q = face_sub.add_parser("check", help="folds, lids in the eyes, lips through each other: poses and FAP sweeps")
    q.add_argument("--json", action="store_true", help="print the report as JSON")
    q.add_argument("--no-sweep", action="store_true", help="only the poses, not each FAP's fold-free range")
    _face_arg(q)
    q.set_defaults(func=_cmd_face_check)
    q = face_sub.add_parser("get", help="download the realistic head (ict-facekit) once, or use $FBA_STUDIO_DATA")
    q.add_argument("name", metavar="NAME", help="the face to get: ict-facekit")
    q.set_defaults(func=_cmd_face_get)
    try:
        from muscles.cli.calibrate import register as register_calibrate  # noqa: PLC0415
    except ImportError:
        pass
    else:
        register_calibrate(face_sub)
    from muscles.cli.fit import register as register_fit  # noqa: PLC0415

    register_fit(face_sub)

    p = sub.add_parser("pose", help="write the face in a pose as a mesh (.ply, .obj, .vtp) for other tools")
    p.add_argument("out", metavar="OUT", help="OUT.ply, OUT.obj or OUT.vtp (vertex order of the face kept)")
    p.add_argument("--fap", action="append", metavar="NAME=VALUE", help="a low-level FAP in FAPU (repeatable)")
    p.add_argument("--viseme", metavar="S1,S2,BLEND", help="viseme selects (numbers or names) and blend 0..63")
    p.add_argument("--expression", metavar="S1,I1[,S2,I2]", help="expressions (numbers or names), intensities")
    _face_arg(p)
    p.set_defaults(func=_cmd_pose)

    p = sub.add_parser("render", help="render a FAP stream to MP4 or PNG frames, or a pose to PNG, off screen")
    p.add_argument("paths", nargs="+", metavar="PATH",
                   help="IN.(fap|fba) OUT.(mp4|folder), or OUT.png with --pose; IN may be - (stdin)")
    p.add_argument("--size", metavar="WxH", help="image size in pixels (default 640x800)")
    p.add_argument("--pose", metavar="NAME[,NAME...]", help="neutral, an expression or a viseme; several: a sheet")
    p.add_argument("--columns", type=int, help="tiles per row of a contact sheet (default: up to 7)")
    p.add_argument("--overwrite", action="store_true",
                   help="render into a folder that is not empty, replacing only its frame_NNNNN.png files")
    p.add_argument("--photo", metavar="PHOTOFACE.json", help="render a photo face instead (muscles.photo.scene)")
    _face_arg(p)
    p.set_defaults(func=_cmd_render)


__all__ = ["register", "face_report", "parse_viseme", "parse_expression", "named_pose", "write_mesh", "FAPS"]
