"""codec.dct.tables: the committed tables are exactly what tools/design_dct_tables.py designs, and say what they are."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

from codec.dct import tables as tables_dct
from codec.dct.huffman import canonical_codes
from codec.dct.stream import NOT_NORMATIVE

ROOT = Path(__file__).resolve().parents[1]


def _designer():
    spec = importlib.util.spec_from_file_location("design_dct_tables", ROOT / "tools" / "design_dct_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_committed_tables_match_a_fresh_design():
    designer = _designer()
    assert designer.main(["--check"]) == 0


def test_design_is_driven_by_the_data(monkeypatch):
    designer = _designer()
    before = designer.generated_block()
    monkeypatch.setattr(designer, "QUANTS", (1,))
    assert designer.generated_block() != before


@pytest.mark.parametrize("name", ["DC_INTRA_LENGTHS", "DC_INTER_LENGTHS", "AC_LENGTHS"])
def test_each_table_is_a_complete_limited_code(name):
    lengths = getattr(tables_dct, name)
    assert max(lengths) <= tables_dct.MAX_CODE_LENGTH
    canonical_codes(lengths)  # raises unless complete


def test_streams_and_info_say_the_tables_are_not_normative():
    assert "not normative" in tables_dct.TABLES_ID
    assert "decodes only with FBA Studio" in NOT_NORMATIVE and "interoperable" in NOT_NORMATIVE
