"""The `fba` command line: the parser, `fba info`, and the conventions every command shares.

The codec's commands (info here; encode and decode in `codec_commands`) need only codec/; the face
commands (`face`, `pose`, `render`, photo faces) come from the sibling modules. Every subcommand takes
-q/-v and --debug (anywhere on the line); `fba --version` reads the package metadata (muscles.cli.provenance).
Exit codes: 0 done, 1 failed (FbaError, OSError on the user's files: one line on stderr, --debug for the
traceback), 2 the command line is wrong, 130 interrupted by Ctrl-C, 143 stopped by SIGTERM; an interrupted
command removes its temporary files (codec.atomic, muscles.render) on the way out.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence

from codec.errors import FbaError
from codec.fapfile import read_fap
from codec.faps import FAPS, GROUPS
from codec.files import BITSTREAM_MAGIC, is_bitstream
from codec.sequence import FapSequence, validate
from muscles.cli import console, provenance
from muscles.cli.codec_commands import register as register_bitstream
from muscles.cli.console import STDIO, UsageError
from muscles.cli.face import register as register_face
from muscles.cli.samples import register as register_samples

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
    if args.file == STDIO:
        data = console.read_input(STDIO)
        if data[:4] == BITSTREAM_MAGIC:
            from codec.bitstream import describe_stream  # noqa: PLC0415

            print("\n".join(describe_stream("<stdin>", data)))
        else:
            print("\n".join(describe_sequence(console.sequence_from_bytes(data, "<stdin>"))))
        return 0
    if is_bitstream(args.file):
        from codec.bitstream import describe_stream  # noqa: PLC0415

        print("\n".join(describe_stream(args.file)))
        return 0
    print("\n".join(describe_sequence(read_fap(args.file))))
    return 0


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("info", help="describe a .fap text file or an .fba bitstream")
    p.add_argument("file", help="a .fap or .fba file, or - for stdin")
    p.set_defaults(func=_cmd_info)
    register_bitstream(sub)


def _common_options(p: argparse.ArgumentParser, top: bool) -> None:
    """-q/-v/--debug. On subcommands their default is SUPPRESS, so that `fba --debug info X` keeps the value
    the top-level parser set (a subparser's defaults would otherwise overwrite it)."""
    d = {} if top else {"default": argparse.SUPPRESS}
    p.add_argument("-q", "--quiet", action="count", help="say less: no progress bars or status lines", **d)
    p.add_argument("-v", "--verbose", action="count", help="say more", **d)
    p.add_argument("--debug", action="store_true", help="show tracebacks for errors", **d)


def _subparsers(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            seen = set()
            for sp in action.choices.values():
                if id(sp) not in seen:
                    seen.add(id(sp))
                    yield sp
                    yield from _subparsers(sp)


def build_parser(registrars: Sequence[Registrar] = ()) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fba", description="MPEG-4 facial animation: encode, decode, inspect and render FAP streams.",
        epilog="Files named - are stdin or stdout. Exit codes: 0 done, 1 failed, 2 usage error, 130 Ctrl-C, "
        "143 SIGTERM.",
    )  # fmt: skip
    parser.add_argument("--version", action="version", version=f"fba {provenance.version()}")
    _common_options(parser, top=True)
    parser.set_defaults(quiet=0, verbose=0, debug=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    register(sub)
    for r in registrars:
        r(sub)
    for sp in _subparsers(parser):
        _common_options(sp, top=False)
    return parser


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that the `finally` blocks remove temporary files."""


def _on_sigterm(signum, frame) -> None:
    raise Terminated


def run(argv: Sequence[str] | None, registrars: Sequence[Registrar] = ()) -> int:
    parser = build_parser(registrars)
    args = parser.parse_args(argv)
    console.level = (args.verbose or 0) - (args.quiet or 0)
    console.data_on_stdout = STDIO in _outputs(args)
    name = " ".join(filter(None, (args.command, getattr(args, "face_command", None))))
    console.detail(f"fba {provenance.version()} from {provenance.home()}")
    start = time.perf_counter()
    try:
        code = int(args.func(args) or 0)
        console.detail(f"fba {name}: {time.perf_counter() - start:.2f} s")
        return code
    except BrokenPipeError:  # `fba info x | head`: the reader left; not an error
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        return 0
    except UsageError as e:
        if args.debug:
            raise
        print(f"fba {name}: error: {e}", file=sys.stderr)
        return 2
    except (FbaError, OSError, KeyError, ValueError) as e:
        if args.debug:
            raise
        print(f"fba {name}: error: {_message(e)}", file=sys.stderr)
        return 1
    finally:
        console.level, console.data_on_stdout = 0, False


def _outputs(args: argparse.Namespace) -> list[str]:
    """The output names of a command's arguments (for `-`: status lines then go to stderr)."""
    return [str(v) for k in ("output", "out", "out_rig") if (v := getattr(args, k, None)) is not None]


def _message(e: BaseException) -> str:
    if isinstance(e, KeyError) and e.args:
        return str(e.args[0])
    if isinstance(e, OSError) and e.strerror:
        return f"{e.filename}: {e.strerror}" if e.filename else e.strerror
    return str(e)


def main(argv: Sequence[str] | None = None) -> int:
    """The `fba` console script: the provenance check, then `run` with Ctrl-C and SIGTERM handled."""
    bad = provenance.problems(("codec", "muscles"))
    for p in provenance.problems(("editor",)):
        print(f"fba: warning: {p}", file=sys.stderr)
    if bad:
        for p in bad:
            print(f"fba: error: {p}", file=sys.stderr)
        return 1
    from muscles.render import offscreen_gl_without_display  # noqa: PLC0415

    offscreen_gl_without_display()  # every renderer of every command, photo faces included
    old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        return run(argv, [register_face, register_samples])
    except KeyboardInterrupt:
        print("fba: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        print("fba: terminated", file=sys.stderr)
        return 143
    finally:
        signal.signal(signal.SIGTERM, old)
