"""`fba-studio [FILE]`: open the editor window on the default face, or on a project file."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fba-studio", description="FBA Studio: MPEG-4 facial animation editor")
    p.add_argument("file", nargs="?", help="a project (.fbaproj) to open; with none, the default face")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    from editor.window import MainWindow, application

    app = application([sys.argv[0]])
    window = MainWindow()
    if args.file:
        window.open_file(args.file)
    window.show()
    return app.exec()


if __name__ == "__main__":
    raise SystemExit(main())
