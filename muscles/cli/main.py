"""The `fba` command line: the parser, `fba info`, and the error policy of every command.

The codec's commands (info here; encode and decode in `codec_commands`) need only codec/; the face
commands (`face`, `pose`, `render`, photo faces) come from the sibling modules. User errors (FbaError,
OSError on the user's files) print one line to stderr and exit 1; `--debug` shows the traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence

from codec.errors import FbaError
from codec.fapfile import read_fap
from codec.faps import FAPS, GROUPS
from codec.files import is_bitstream
from codec.sequence import FapSequence, validate
from muscles.cli.codec_commands import register as register_bitstream
from muscles.cli.face import register as register_face

Registrar = Callable[["argparse._SubParsersAction"], None]


def describe_sequence(seq: FapSequence) -> list[str]:
    """Human-readable summary lines: frames, rate, duration, active FAPs per group with ranges."""
    out = [
        f"name:       {seq.name}",
        f"frames:     {len(seq)}",
        f"frame rate: {float(seq.fps):g} fps" + (f" ({seq.fps})" if seq.fps.denominator != 1 else ""),
        f"duration:   {seq.duration:.3f} s",
    ]
    active = seq.mask.any(axis=0)
    out.append("active FAPs per group:")
    for g in GROUPS:
        nums = [f.number for f in g.faps if active[f.index]]
        out.append(f"  group {g.number:2d} ({g.title}): {len(nums)}/{g.size}")
    out.append("value ranges of active FAPs:")
    for f in FAPS:
        if not active[f.index]:
            continue
        sent = seq.mask[:, f.index]
        if f.number == 1:
            v = seq.viseme[sent]
            out.append(
                f"  {f.number:2d} {f.name:22s} select1 {v[:, 0].min()}..{v[:, 0].max()}, "
                f"blend {v[:, 2].min()}..{v[:, 2].max()}"
            )
        elif f.number == 2:
            e = seq.expression[sent]
            out.append(
                f"  {f.number:2d} {f.name:22s} select1 {e[:, 0].min()}..{e[:, 0].max()}, "
                f"intensity1 {e[:, 1].min()}..{e[:, 1].max()}"
            )
        else:
            vals = seq.values[sent, f.index]
            out.append(f"  {f.number:2d} {f.name:22s} min {vals.min():7d}  max {vals.max():7d}  {f.unit}")
    issues = validate(seq)
    if issues:
        out.append(f"out of the standard's ranges: {len(issues)} values, first: {issues[0]}")
    return out


def _cmd_info(args: argparse.Namespace) -> int:
    if is_bitstream(args.file):
        from codec.bitstream import describe_stream  # noqa: PLC0415

        print("\n".join(describe_stream(args.file)))
        return 0
    print("\n".join(describe_sequence(read_fap(args.file))))
    return 0


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("info", help="describe a .fap text file or an .fba bitstream")
    p.add_argument("file")
    p.set_defaults(func=_cmd_info)
    register_bitstream(sub)


def build_parser(registrars: Sequence[Registrar] = ()) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fba", description="MPEG-4 facial animation: encode, decode, inspect and render FAP streams."
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks for errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    register(sub)
    for r in registrars:
        r(sub)
    return parser


def run(argv: Sequence[str] | None, registrars: Sequence[Registrar] = ()) -> int:
    parser = build_parser(registrars)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # `fba info x | head`: the reader left; not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        return 0
    except (FbaError, OSError, KeyError, ValueError) as e:
        if args.debug:
            raise
        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        print(f"fba {args.command}: error: {msg}", file=sys.stderr)
        return 1


def main(argv: Sequence[str] | None = None) -> int:
    return run(argv, [register_face])


