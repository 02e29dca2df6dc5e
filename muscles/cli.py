"""The `fba` command line: the codec's commands plus the face commands (face, pose, render)."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from codec import cli as codec_cli


def _registrars() -> list:
    out = []
    try:
        from muscles.cli_face import register  # noqa: PLC0415
    except ImportError:
        return out
    out.append(register)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    return codec_cli.run(argv, _registrars())


if __name__ == "__main__":
    sys.exit(main())
