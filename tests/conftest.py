"""Shared test fixtures. `../shared/fixtures` is beside the project in the workplace and in CI,
but not in a fresh clone elsewhere: tests that need it skip with the reason."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest

# Tests never see (nor leave) a user's crash-recovery files: a window would offer to recover them in a modal
# dialog, and every later GUI test would wait on it. Tests that need their own folder set their own.
os.environ["FBA_STUDIO_RECOVERY_DIR"] = tempfile.mkdtemp(prefix="fba-studio-test-recovery-")

ROOT = Path(__file__).resolve().parents[1]
SHARED_FIXTURES = ROOT.parent / "shared" / "fixtures" / "xface-fap"
XFACE_FILES = sorted(SHARED_FIXTURES.glob("*.fap")) if SHARED_FIXTURES.is_dir() else []


@pytest.fixture
def xface_dir() -> Path:
    if not XFACE_FILES:
        pytest.skip(f"shared fixtures not found at {SHARED_FIXTURES} (a clone outside the workplace has none)")
    return SHARED_FIXTURES


def xface_params():
    """Parametrise a test over the eight Xface fixtures (one skipped case when they are absent)."""
    if XFACE_FILES:
        return [pytest.param(p, id=p.name) for p in XFACE_FILES]
    return [pytest.param(None, marks=pytest.mark.skip(reason=f"shared fixtures not found at {SHARED_FIXTURES}"))]


# ----------------------------------------------------------------------------------------- Hypothesis
# Property tests run with one fixed seed, printed in the header, so that a failure found anywhere (CI, another
# CPU) is the same failure everywhere; each counterexample found becomes an explicit @example. To explore new
# inputs, run with FBA_HYPOTHESIS_SEED=random (or --hypothesis-seed=N for a given one).
HYPOTHESIS_SEED = "20261217"


def _hypothesis_seed(config: pytest.Config) -> str | None:
    given = config.getoption("hypothesis_seed", None)
    if given is not None:
        return str(given)
    env = os.environ.get("FBA_HYPOTHESIS_SEED", HYPOTHESIS_SEED)
    return None if env == "random" else env


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config: pytest.Config) -> None:
    from hypothesis import settings  # noqa: PLC0415

    # No example database in CI: a fresh clone replays nothing, so a run depends on the seed alone.
    settings.register_profile("ci", database=None, print_blob=True)
    settings.register_profile("dev", print_blob=True)
    settings.load_profile("ci" if os.environ.get("CI") else "dev")
    seed = _hypothesis_seed(config)
    if seed is not None and hasattr(config.option, "hypothesis_seed"):
        config.option.hypothesis_seed = seed  # read by Hypothesis' own pytest_configure, which runs after this


def pytest_report_header(config: pytest.Config) -> str:
    from hypothesis import settings  # noqa: PLC0415

    seed = config.getoption("hypothesis_seed", None)
    how = f"seed {seed}" if seed is not None else "a random seed (FBA_HYPOTHESIS_SEED=random)"
    return f"hypothesis: {how}, profile {settings.get_current_profile_name()!r}"
