"""`fba-studio [FILE]`: open the editor window on the default face, or on a project file."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    from muscles.cli.provenance import version  # noqa: PLC0415

    p = argparse.ArgumentParser(prog="fba-studio", description="FBA Studio: MPEG-4 facial animation editor")
    p.add_argument("file", nargs="?", help="a project (.fbaproj), a .fap or .fba stream, or a photo face (.json) "
                   "to open; with none, the face of the last session or the built-in one")
    p.add_argument("--version", action="version", version=f"fba-studio {version()}")
    return p


def no_display() -> str | None:
    """Why no window can open here (Linux with neither X11 nor Wayland nor a chosen Qt platform), else None.
    Qt would abort with a core dump; a virtual screen (xvfb-run) only serves screenshots and tests."""
    if not sys.platform.startswith("linux") or os.environ.get("QT_QPA_PLATFORM"):
        return None
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return ("fba-studio: error: no display (DISPLAY and WAYLAND_DISPLAY are unset): run it on a desktop, or on a "
            "virtual screen nobody sees with: xvfb-run -a fba-studio")


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    from muscles.cli.provenance import problems  # noqa: PLC0415

    bad = problems()
    for p in bad:
        print(f"fba-studio: error: {p}", file=sys.stderr)
    if not bad and no_display():
        print(no_display(), file=sys.stderr)
    if bad or no_display():
        return 1
    from editor.window import MainWindow, application

    app = application([sys.argv[0]])
    window = MainWindow()
    if args.file:
        window.open_file(args.file)
    window.show()
    return app.exec()


if __name__ == "__main__":
    raise SystemExit(main())
