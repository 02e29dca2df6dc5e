"""Shared test fixtures. `../shared/fixtures` is beside the project in the workplace and in CI,
but not in a fresh clone elsewhere: tests that need it skip with the reason."""

from __future__ import annotations

from pathlib import Path

import pytest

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
