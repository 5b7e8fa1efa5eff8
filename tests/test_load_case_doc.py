"""The COLES 930 load-case table of docs/load_cases.md §7 is what the product computes
(benchmarks/load_case_numbers.py: static closed forms and the exact rigid chart)."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

from tests.markdown_tables import numeric_table

ROOT = Path(__file__).resolve().parents[1]


def _doc_table() -> dict[str, list[float]]:
    cols, rows = numeric_table(ROOT / "docs" / "load_cases.md", "R (m) | still, level")
    return {c: [r[k] for r in rows] for k, c in enumerate(cols)}


def test_load_case_table_is_computed():
    spec = importlib.util.spec_from_file_location("lcn", ROOT / "benchmarks" / "load_case_numbers.py")
    lcn = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(lcn)
    table = _doc_table()
    assert table["R (m)"] == list(lcn.RADII)
    for name, args in lcn.COLUMNS.items():
        got = lcn.column(*args)
        assert np.abs(np.array(table[name]) - got).max() <= 0.051, name
