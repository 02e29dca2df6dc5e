"""Property tests run with the fixed seed that the header prints (tests/conftest.py), unless told otherwise."""

from __future__ import annotations

import os

import pytest
from hypothesis import core, given, settings
from hypothesis import strategies as st

from tests.conftest import HYPOTHESIS_SEED, _hypothesis_seed

_drawn: list[int] = []


def test_the_seed_is_forced(pytestconfig):
    if os.environ.get("FBA_HYPOTHESIS_SEED") == "random":
        pytest.skip("FBA_HYPOTHESIS_SEED=random: exploring, no fixed seed")
    seed = pytestconfig.getoption("hypothesis_seed")
    assert seed is not None and core.global_force_seed == int(seed)


class _Config:
    def __init__(self, seed=None) -> None:
        self.seed = seed

    def getoption(self, name, default=None):
        return self.seed


def test_the_seed_comes_from_the_option_then_the_environment_then_the_default(monkeypatch):
    monkeypatch.delenv("FBA_HYPOTHESIS_SEED", raising=False)
    assert _hypothesis_seed(_Config()) == HYPOTHESIS_SEED
    assert _hypothesis_seed(_Config(7)) == "7"
    monkeypatch.setenv("FBA_HYPOTHESIS_SEED", "42")
    assert _hypothesis_seed(_Config()) == "42"
    monkeypatch.setenv("FBA_HYPOTHESIS_SEED", "random")
    assert _hypothesis_seed(_Config()) is None


@settings(max_examples=5, database=None)
@given(st.integers())
def _draw(n: int) -> None:
    _drawn.append(n)


def test_the_same_seed_draws_the_same_examples(pytestconfig):
    if core.global_force_seed is None:
        pytest.skip("no fixed seed in this run")
    _drawn.clear()
    _draw()
    first = list(_drawn)
    _drawn.clear()
    _draw()
    assert first == _drawn and len(first) == 5
