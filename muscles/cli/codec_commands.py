"""`fba encode` and `fba decode`: .fap text <-> .fba bitstream (registered by codec.cli when present)."""

from __future__ import annotations

import argparse
import sys

from codec.bitstream import MODES, decode_full, encode
from codec.encoder import POLICIES
from codec.errors import BitstreamError
from codec.fapfile import format_fap, read_fap
from muscles.cli.console import STDIO, check_output, read_input, say, sequence_from_bytes, write_output


def _cmd_encode(args: argparse.Namespace) -> int:
    check_output(args.output, inputs=[args.input])
    seq = sequence_from_bytes(read_input(STDIO), "<stdin>") if args.input == STDIO else read_fap(args.input)
    data = encode(seq, quant=args.quant, intra_period=args.intra_period, start_codes=args.start_codes,
                  policy=args.policy, mode=args.mode)
    write_output(args.output, data)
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
    say(f"{args.output}: {len(seq)} frames" + (f", {len(res.events)} errors skipped" if res.events else ""))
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
    p = sub.add_parser("encode", help="encode a .fap text file as an MPEG-4 FBA bitstream (.fba)")
    p.add_argument("input", metavar="IN.fap", help="a .fap file, or - for stdin")
    p.add_argument("output", metavar="OUT.fba", help="the bitstream to write, or - for stdout")
    p.add_argument("--quant", type=_quant, default=1, help="fap_quant 0..31 (0 = unquantised; default 1)")
    p.add_argument("--intra-period", type=_positive, default=None,
                   help="frames between I-planes (default 25; the default policy without --start-codes, whose "
                   "I-planes cannot be reached by seeking, puts them only where the mask changes)")
    p.add_argument("--start-codes", action="store_true", help="write plane start codes at I-planes (resync)")
    p.add_argument("--policy", choices=POLICIES, default="default", help="encoder policy (default: default)")
    p.add_argument("--mode", choices=MODES, default="predictive", help="coding mode (default: predictive)")
    p.set_defaults(func=_cmd_encode)
    p = sub.add_parser("decode", help="decode an MPEG-4 FBA bitstream (.fba) to a .fap text file")
    p.add_argument("input", metavar="IN.fba", help="an .fba file, or - for stdin")
    p.add_argument("output", metavar="OUT.fap", help="the .fap text to write, or - for stdout")
    p.add_argument("--resync", action="store_true", help="skip to the next I-plane start code after an error")
    p.set_defaults(func=_cmd_decode)
