"""`fba face fit` and `fba face tune`: the muscle model measured against target shapes (muscles.fidelity).

* ``fba face fit TARGET.obj [--face F] [--json]``: the low-level FAPs (``name=value``, ready for
  ``fba pose --fap``) whose deformation best matches TARGET over the skin, and the residual;
* ``fba face tune TARGET.obj... [--face F] --out RIG.json [--hold-out NAME] [--muscles A,B]``: a rig whose
  muscle radii and ellipses lower the summed residual of the fits (a table of the residual before and after per target).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path


def _load(args: argparse.Namespace):
    from muscles.rig_build import load_face_and_rig  # noqa: PLC0415

    return load_face_and_rig(getattr(args, "face", None))


def _cmd_fit(args: argparse.Namespace) -> int:
    from muscles.deform import Deformer  # noqa: PLC0415
    from muscles.fidelity.fit import Fitter, load_target  # noqa: PLC0415

    face, rig = _load(args)
    target = load_target(args.target, face)
    res = Fitter(Deformer(face, rig)).fit(target)
    faps = res.named()
    if args.json:
        print(json.dumps({"faps": faps, "rms_mm": round(res.rms_mm, 4), "relative": round(res.relative, 4),
                          "held_back": res.held}))  # fmt: skip
        return 0
    for name, value in faps.items():
        print(f"{name}={value:g}")
    print(f"# residual: rms {res.rms_mm:.3f} mm over the {int(res.moved.sum())} skin vertices the target moves; "
          f"relative {res.relative:.3f} (0 perfect, 1 no better than neutral)")  # fmt: skip
    if res.held:
        print(f"# held back so that the face does not fold: {', '.join(res.held)}")
    return 0


def _face_ref_for(args: argparse.Namespace, rig, out: Path) -> str:
    """The tuned rig's ``face`` field: the face file relative to the new rig's folder, where there is one."""
    from muscles.faces.mesh import DEFAULT_FACE_PATH  # noqa: PLC0415
    from muscles.rig_file import face_file_of  # noqa: PLC0415

    arg = getattr(args, "face", None)
    if arg is None:
        src = DEFAULT_FACE_PATH
    elif Path(arg).suffix.lower() == ".npz":
        src = Path(arg)
    elif Path(arg).is_file():
        src = face_file_of(rig, arg)
    else:
        return rig.face  # a named face (ict-facekit): its reference already resolves wherever the rig is
    return os.path.relpath(Path(src).resolve(), out.resolve().parent)


def _cmd_tune(args: argparse.Namespace) -> int:
    from muscles.fidelity.fit import load_target  # noqa: PLC0415
    from muscles.fidelity.tune import Tuner  # noqa: PLC0415
    from muscles.rig_file import save_rig  # noqa: PLC0415

    face, rig = _load(args)
    targets = {Path(t).stem: load_target(t, face) for t in args.targets}
    held = args.hold_out
    if held is not None and held not in targets:
        raise ValueError(f"--hold-out {held!r}: not one of the targets ({', '.join(targets)})")
    train = [n for n in targets if n != held]
    if not train:
        raise ValueError("--hold-out leaves no target to tune on")
    tuner = Tuner(face, rig, targets, muscles=args.muscles.split(",") if args.muscles else None)
    report = tuner.run(train=train, budget_s=args.budget)
    out = Path(args.out)
    tuner.rig.face = _face_ref_for(args, rig, out)
    save_rig(tuner.rig, out)
    width = max(len(n) for n in report.names)
    print(f"{'target':<{width}}  built  tuned")
    for n, b, a in zip(report.names, report.before, report.after):
        print(f"{n:<{width}}  {b:5.3f}  {a:5.3f}{'  (held out)' if n == held else ''}")
    for label, factor in report.changes:
        print(f"# {label} x{factor:.3f}")
    print(f"wrote {out} ({report.evaluations} fits in {report.seconds:.0f} s)", file=sys.stderr)
    return 0


def register(face_sub: "argparse._SubParsersAction") -> None:
    """Add ``fit`` and ``tune`` under ``fba face``."""
    q = face_sub.add_parser("fit", help="the FAPs that best match a target shape (OBJ, the face's vertex order)")
    q.add_argument("target", metavar="TARGET.obj", help="the face's vertices in the face's order (v lines)")
    q.add_argument("--face", metavar="RIG", help="rig file (or face .npz) to use instead of the default face")
    q.add_argument("--json", action="store_true", help='print {"faps": {name: value}, "rms_mm": x, "relative": y}')
    q.set_defaults(func=_cmd_fit)
    q = face_sub.add_parser("tune", help="tune muscle radii and ellipses to target shapes; write a new rig")
    q.add_argument("targets", nargs="+", metavar="TARGET.obj", help="target shapes (the face's vertex order)")
    q.add_argument("--face", metavar="RIG", help="rig file (or face .npz) to start from instead of the default")
    q.add_argument("--out", required=True, metavar="RIG.json", help="where to write the tuned rig")
    q.add_argument("--hold-out", metavar="NAME", help="a target (file stem) left out of tuning, reported only")
    q.add_argument("--muscles", metavar="A,B", help="tune these muscles (and their twins) only")
    q.add_argument("--budget", type=float, default=600.0, metavar="S", help="time limit in seconds (default 600)")
    q.set_defaults(func=_cmd_tune)
