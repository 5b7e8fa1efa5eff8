"""The COLES 930 load-case table of docs/load_cases.md §7 is what the product computes
(benchmarks/load_case_numbers.py: static closed forms and the exact rigid chart)."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _doc_table() -> dict[str, list[float]]:
    lines = [ln for ln in (ROOT / "docs" / "load_cases.md").read_text().splitlines()
             if ln.startswith("| ")]
    head = next(i for i, ln in enumerate(lines) if ln.startswith("| R (m) | still, level"))
    cols = [c.strip() for c in lines[head].strip("|").split("|")]
    rows = []
    for ln in lines[head + 1:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if len(cells) != len(cols) or not cells[0][0].isdigit():
            break
        rows.append([float(c) for c in cells])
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
