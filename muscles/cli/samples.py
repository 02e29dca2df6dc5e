"""`fba samples [DIR]`: list the sample files that ship inside the package, or copy them into DIR.

The README's examples name these files; installed as a wheel (pipx, uv tool) they live in site-packages,
where nobody should have to look for them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from codec.atomic import atomic_write
from codec.fapfile import read_fap
from muscles.cli.console import OutputError, say


def sample_files() -> list[Path]:
    """The bundled .fap samples (assets/samples) and the photo face of the README (assets/photo: its image is
    scikit-image's astronaut, named, not a file, so the copy works anywhere)."""
    import assets  # noqa: PLC0415

    root = Path(assets.__file__).parent
    return sorted((root / "samples").glob("*.fap")) + sorted((root / "photo").glob("*.json"))


def _cmd_samples(args: argparse.Namespace) -> int:
    files = sample_files()
    if args.dir is None:
        for f in files:
            if f.suffix == ".fap":
                seq = read_fap(f)
                print(f"{f.name:20s} {len(seq):5d} frames  {seq.duration:6.2f} s  {f}")
            else:
                print(f"{f.name:20s} a photo face (fba render --photo {f.name}; needs the photo extra)  {f}")
        say("copy them out with: fba samples DIR")
        return 0
    out = Path(args.dir)
    if not out.is_dir():
        raise OutputError(f"{out}: no such folder")
    clash = [f.name for f in files if (out / f.name).exists()]
    if clash and not args.overwrite:
        raise OutputError(f"{out}: already holds {', '.join(clash)}; give --overwrite to replace them")
    for f in files:
        atomic_write(out / f.name, f.read_bytes())
    say(f"copied {len(files)} samples to {out}: {', '.join(f.name for f in files)}")
    return 0


def register(sub: "argparse._SubParsersAction") -> None:
    p = sub.add_parser("samples", help="list the bundled sample sequences, or copy them into a folder")
    p.add_argument("dir", nargs="?", metavar="DIR", help="folder to copy the samples into")
    p.add_argument("--overwrite", action="store_true", help="replace samples of the same names in DIR")
    p.set_defaults(func=_cmd_samples)
