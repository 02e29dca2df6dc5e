"""`fba encode` and `fba decode`: .fap text <-> .fba bitstream (registered by codec.cli when present)."""

from __future__ import annotations

import argparse
import sys

from codec.bitstream import MODES, decode_full, encode
from codec.encoder import POLICIES
from codec.errors import BitstreamError, EncodeError
from codec.fapfile import format_fap, read_fap
from muscles.cli.console import STDIO, check_output, read_input, say, sequence_from_bytes, warn, write_output

#: What `fba encode --help` and the warnings say about interoperability (docs/codec.md, "Interoperability").
NO_START_CODES = ("without --start-codes (or --robust) the stream has no resync point: one bit error loses "
                  "everything after it")
DCT_ONLY_HERE = ("uses the DCT mode (fba_object_coding_type 1), whose segment syntax is FBA Studio's own (spec 5.9 "
                 "is unverified): only FBA Studio decodes it; --mode predictive writes what other decoders read")


def _cmd_encode(args: argparse.Namespace) -> int:
    check_output(args.output, inputs=[args.input])
    seq = sequence_from_bytes(read_input(STDIO), "<stdin>") if args.input == STDIO else read_fap(args.input)
    start_codes, period = args.start_codes, args.intra_period
    if args.robust:  # a resync point about every second
        start_codes = True
        period = period or max(1, round(float(seq.fps)))
    try:
        if args.mode == "auto":
            from codec.dct.auto import choose  # noqa: PLC0415

            chosen = choose(seq, quant=args.quant, intra_period=period, start_codes=start_codes, policy=args.policy)
            data, used = chosen.data, chosen.mode
        else:
            data = encode(seq, quant=args.quant, intra_period=period, start_codes=start_codes, policy=args.policy,
                          mode=args.mode)
            used = args.mode
    except EncodeError as e:
        raise EncodeError(f"{args.input}: {e}") from None
    write_output(args.output, data)
    if used != "predictive":
        what = f"--mode auto chose {'DCT' if used == 'dct' else 'DCT for some chunks'}, so the stream" \
            if args.mode == "auto" else "the stream"
        warn(f"fba encode: warning: {args.output}: {what} {DCT_ONLY_HERE}")
    span = int(seq.frame_numbers[-1] - seq.frame_numbers[0] + 1) if len(seq) else 0
    rate = len(data) * 8 / (span / float(seq.fps)) / 1000 if span else 0.0
    say(f"{args.output}: {len(seq)} frames, {len(data)} bytes, "
        f"{len(data) * 8 / max(span, 1):.1f} bits/frame, {rate:.2f} kbit/s")
    return 0


def _cmd_decode(args: argparse.Namespace) -> int:
    check_output(args.output, inputs=[args.input])
    data = read_input(args.input)
    try:
        res = decode_full(data, resync=args.resync)
    except BitstreamError as e:
        raise BitstreamError(f"{e.detail} (in {args.input})", bit=e.bit, frame=e.frame, field=e.field) from None
    for e in res.events:
        print(f"fba decode: {args.input}: resync {e}", file=sys.stderr)
    for n in res.notes:
        print(f"fba decode: {args.input}: note: {n}", file=sys.stderr)
    seq = res.sequence
    seq.name = "stdout" if args.output == STDIO else args.output
    write_output(args.output, format_fap(seq))
    losses = ""
    if res.events:
        known = [e for e in res.events if e.frames_lost is not None]
        losses = f", {len(res.events)} losses resynchronised"
        if known:
            losses += f", {res.frames_lost} frames lost (held from the frame before)"
        if len(known) < len(res.events):
            losses += f"; {len(res.events) - len(known)} losses of an unknown number of frames"
    say(f"{args.output}: {len(seq)} frames" + losses)
    return 0


def _quant(text: str) -> int:
    q = int(text)
    if not 0 <= q <= 31:
        raise argparse.ArgumentTypeError(f"fap_quant must be 0..31, got {q}")
    return q


def _positive(text: str) -> int:
    n = int(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive number of frames, got {n}")
    return n


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("encode", help="encode a .fap text file as an MPEG-4 FBA bitstream (.fba)",
                       description="Encode a .fap text file as an MPEG-4 FBA bitstream. Note: "
                       f"{NO_START_CODES}; --robust adds a resync point about every second.")
    p.add_argument("input", metavar="IN.fap", help="a .fap file, or - for stdin")
    p.add_argument("output", metavar="OUT.fba", help="the bitstream to write, or - for stdout")
    p.add_argument("--quant", type=_quant, default=1, help="fap_quant 0..31 (0 = unquantised; default 1)")
    p.add_argument("--intra-period", type=_positive, default=None,
                   help="frames between I-planes (default 25; the default policy without --start-codes, whose "
                   "I-planes cannot be reached by seeking, puts them only where the mask changes)")
    p.add_argument("--start-codes", action="store_true",
                   help="write plane start codes (and time codes) at I-planes, so that `fba decode --resync` can "
                   f"recover after an error; {NO_START_CODES}")
    p.add_argument("--robust", action="store_true",
                   help="start codes about every second: --start-codes with --intra-period set to the frame rate "
                   "(unless given)")
    p.add_argument("--policy", choices=POLICIES, default="default", help="encoder policy (default: default)")
    p.add_argument("--mode", choices=MODES, default="predictive",
                   help="coding mode (default: predictive, what other MPEG-4 decoders read); dct and auto (which "
                   "may choose dct) write streams only FBA Studio decodes, and say so on stderr")
    p.set_defaults(func=_cmd_encode)
    p = sub.add_parser("decode", help="decode an MPEG-4 FBA bitstream (.fba) to a .fap text file")
    p.add_argument("input", metavar="IN.fba", help="an .fba file, or - for stdin")
    p.add_argument("output", metavar="OUT.fap", help="the .fap text to write, or - for stdout")
    p.add_argument("--resync", action="store_true", help="skip to the next I-plane start code after an error")
    p.set_defaults(func=_cmd_decode)
