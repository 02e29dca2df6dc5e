"""`fba face calibrate`, `fba face import`, `fba face features`: other faces on the command line.

`muscles.cli.face` adds these to the `fba face` subcommands by calling `register(face_subparsers)`.
Each command that writes a rig also writes the rig's face beside it (``NAME.face.npz`` next to ``NAME.json``)
and makes the rig point at it, so that ``--face NAME.json`` loads both.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from muscles.cli.console import check_output, say
from muscles.faces.featurefile import FeaturePoints, read_feature_points, write_feature_points


def face_path_for(rig_path: "str | Path") -> Path:
    """Where the face of a rig file lives: beside it, ``<stem>.face.npz``."""
    p = Path(rig_path)
    return p.with_name(p.stem + ".face.npz")


def load_face_and_rig(rig_path: "str | Path | None" = None):
    """A rig and the face it points at (``--face RIG``); the default face and rig for None (muscles.rig's rule)."""
    from muscles.rig_build import load_face_and_rig as from_rig  # noqa: PLC0415

    return from_rig(rig_path)


def check_rig_output(out_rig: str, *inputs: "str | None") -> None:
    """Before any work: OUT_RIG is a .json in an existing folder, and neither it nor its face file beside it
    is one of the inputs (so a failure cannot leave half the output, and nothing overwrites an input)."""
    used = [i for i in inputs if i]
    check_output(out_rig, (".json",), "a rig", inputs=used)
    check_output(face_path_for(out_rig), None, "the rig's face", inputs=used)


def _load_base(args: argparse.Namespace):
    """The face and rig to start from: ``--face RIG`` or the default face and rig."""
    return load_face_and_rig(getattr(args, "face", None))


def write_rig_and_face(out_rig: "str | Path", face, template=None):
    """Build the face's rig from ``template``, save the face beside OUT_RIG and the rig pointing at it.

    Returns (rig, face file).
    """
    from muscles.faces.mesh import save_face  # noqa: PLC0415
    from muscles.rig_build import build_rig  # noqa: PLC0415
    from muscles.rig_file import save_rig

    face_file = face_path_for(out_rig)
    rig = build_rig(face, template=template, face_ref=face_file.name)
    existed = face_file.exists()
    save_face(face, face_file)
    try:
        save_rig(rig, out_rig)
    except BaseException:  # a failed or interrupted rig write leaves no new face file without its rig
        if not existed:
            face_file.unlink(missing_ok=True)
        raise
    return rig, face_file


def _fapu_line(rig_or_face) -> str:
    from codec.fapu import Fapu  # noqa: PLC0415

    fapu = rig_or_face if isinstance(rig_or_face, Fapu) else Fapu.from_feature_points(rig_or_face.fp_positions())
    return "FAPU0 (mm): " + ", ".join(f"{k}0 {fapu[k] * 1024:.2f}" for k in ("ES", "ENS", "MNS", "MW", "IRISD"))


def _cmd_calibrate(args: argparse.Namespace) -> int:
    from muscles.faces.calibrate import calibrate_face  # noqa: PLC0415

    check_rig_output(args.out_rig, args.features, args.face)
    targets = read_feature_points(args.features)
    base_face, base_rig = _load_base(args)
    face, report = calibrate_face(base_face, targets, name=args.name or Path(args.out_rig).stem)
    _, face_file = write_rig_and_face(args.out_rig, face, base_rig)
    for line in report.lines():
        print(line)
    print(_fapu_line(face))
    say(f"wrote {args.out_rig} and {face_file}")
    return 0


def _cmd_import(args: argparse.Namespace) -> int:
    from muscles.faces.importer import import_face, read_mesh  # noqa: PLC0415

    check_rig_output(args.out_rig, args.mesh, args.features, args.face)
    raw = read_mesh(args.mesh)
    features = None if args.features == "-" else read_feature_points(args.features)
    base_face, base_rig = _load_base(args)
    face, report = import_face(raw, features, template=base_face, max_snap=args.max_snap,
                               name=args.name or Path(args.out_rig).stem)
    _, face_file = write_rig_and_face(args.out_rig, face, base_rig)
    print(f"imported {args.mesh}: {face.n_vertices} vertices, {len(face.triangles)} triangles")
    for line in report.lines():
        print(line)
    print(_fapu_line(face))
    say(f"wrote {args.out_rig} and {face_file}")
    return 0


def _cmd_features(args: argparse.Namespace) -> int:
    check_output(args.out, None, "the feature points", inputs=[args.face] if args.face else [])
    face, _ = _load_base(args)
    pts = FeaturePoints.from_coords(face.fp_positions())
    scale = np.ones(3)
    if args.scale:
        if len(args.scale) not in (1, 3):
            raise ValueError("--scale takes one factor or three (x y z)")
        scale = np.broadcast_to(np.asarray(args.scale, float), 3)
    pts.coords = {k: v * scale for k, v in pts.coords.items()}
    write_feature_points(args.out, pts)
    say(f"wrote {len(pts)} feature points of face {face.name!r} to {args.out}")
    return 0


def register(face_sub: "argparse._SubParsersAction") -> None:
    """Add calibrate, import and features to the `fba face` subcommands."""
    p = face_sub.add_parser(
        "calibrate",
        help="warp a face to target feature points (FDP calibration) and build its rig",
        description="Warp the face (the default one, or --face RIG's) so that the feature points listed in "
        "FEATURES land on their coordinates; unlisted points follow smoothly. Recomputes the FAPU, refits the "
        "muscles and writes OUT_RIG plus its face beside it.",
    )
    p.add_argument("features", metavar="FEATURES", help="feature-point file (JSON or 'group.index x y z' text)")
    p.add_argument("out_rig", metavar="OUT_RIG", help="rig file to write (its face is written beside it)")
    p.add_argument("--face", metavar="RIG", help="start from this rig and its face instead of the default")
    p.add_argument("--name", help="name of the new face (default: OUT_RIG's stem)")
    p.set_defaults(func=_cmd_calibrate)

    p = face_sub.add_parser(
        "import",
        help="make a face and rig from a user mesh (OBJ/PLY/STL/VTK or CANDIDE-3 .wfm) and its feature points",
        description="Read MESH, place its feature points (vertex ids, or coordinates snapped to the nearest "
        "vertex), find vertex groups from them and build a rig from the default muscle layout scaled by the "
        "mesh's FAPU. FEATURES may be '-' for a .wfm file that carries its own feature-point mapping.",
    )
    p.add_argument("mesh", metavar="MESH")
    p.add_argument("features", metavar="FEATURES", help="feature-point file, or '-' for none")
    p.add_argument("out_rig", metavar="OUT_RIG")
    p.add_argument("--face", metavar="RIG", help="template rig and face (default: the default face)")
    p.add_argument("--max-snap", type=float, default=None, metavar="DIST",
                   help="largest distance from a feature point to its vertex (default: 2%% of the mesh's size)")
    p.add_argument("--name", help="name of the new face (default: OUT_RIG's stem)")
    p.set_defaults(func=_cmd_import)

    p = face_sub.add_parser(
        "features",
        help="write a face's feature points to a file (a starting point for calibration targets)",
    )
    p.add_argument("out", metavar="OUT", help="feature-point file to write (.json for JSON, else text)")
    p.add_argument("--face", metavar="RIG", help="the rig whose face to use (default: the default face)")
    p.add_argument("--scale", type=float, nargs="+", metavar="S",
                   help="multiply the coordinates by S (or by SX SY SZ per axis)")
    p.set_defaults(func=_cmd_features)
