"""Which FBA Studio is running: its version (from the package metadata) and whether the imported top-level
packages are this distribution's.

The design's top-level names (`codec`, `muscles`, `editor`) are generic: PyPI has packages called `editor`
and `codec`, and installing then removing one of them in the same environment deletes or replaces FBA
Studio's files (seen: PyPI's `editor` took `editor/__init__.py` with it). Both `fba` and `fba-studio` check at
start-up that each package sits beside `muscles`, is a regular package, and holds a module only FBA Studio's
has; an isolated install (pipx, uv tool, a venv) avoids the collision.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

DISTRIBUTION = "fba-studio"
#: Each top-level package, and a module of it that no same-named package of another project is likely to have.
PACKAGES = {"codec": "fapfile.py", "muscles": "deform.py", "editor": "window.py"}
ISOLATED = "install FBA Studio in an environment of its own (pipx install, uv tool install, or tools/setup.sh's .venv)"


def version() -> str:
    """The version in the installed metadata; in a checkout run without installing, pyproject.toml's."""
    from importlib.metadata import PackageNotFoundError  # noqa: PLC0415
    from importlib.metadata import version as dist_version  # noqa: PLC0415

    try:
        return dist_version(DISTRIBUTION)
    except PackageNotFoundError:
        pass
    pyproject = home() / "pyproject.toml"
    try:
        import tomllib  # noqa: PLC0415

        return tomllib.loads(pyproject.read_text())["project"]["version"] + " (not installed: a checkout)"
    except (OSError, KeyError, ValueError):
        return "unknown (no package metadata)"


def home() -> Path:
    """The folder that holds this distribution's top-level packages (muscles' parent)."""
    import muscles  # noqa: PLC0415

    return Path(os.path.abspath(muscles.__file__)).parent.parent


def problems(names: tuple[str, ...] = tuple(PACKAGES)) -> list[str]:
    """One sentence per package in ``names`` that is not this distribution's (empty when all are)."""
    here = home()
    out = []
    for name in names:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):
            spec = None
        if spec is None:
            out.append(f"package '{name}' is missing from {here}: the installation is incomplete; {ISOLATED}")
            continue
        origin = spec.origin if spec.origin not in (None, "namespace") else None
        if origin is None or Path(origin).name != "__init__.py":
            where = ", ".join(spec.submodule_search_locations or []) or origin or "?"
            out.append(f"package '{name}' at {where} has no __init__.py: another package named '{name}' was "
                       f"probably installed and removed in this environment; reinstall, or {ISOLATED}")
            continue
        folder = Path(os.path.abspath(origin)).parent
        if folder.parent != here:
            out.append(f"package '{name}' is imported from {folder}, not from FBA Studio's {here / name}: another "
                       f"package named '{name}' comes first on the path; {ISOLATED}")
        elif not (folder / PACKAGES[name]).is_file():
            out.append(f"package '{name}' at {folder} is not FBA Studio's (it has no {PACKAGES[name]}): another "
                       f"package named '{name}' replaced it; reinstall, or {ISOLATED}")
    return out
