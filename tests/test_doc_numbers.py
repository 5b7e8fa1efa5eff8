"""The measured tables of docs/operator_motions.md are those of the shipped default (the
config's boom theory): one cheap entry recomputed with the product's command. The full-motion
point at 10 m is the entry that tells the boom theories apart (94.5 kN second-order, 82.7 kN
linear; benchmarks/operator_motion_numbers.py computes the whole table)."""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from flexcrane_cli.charts.tipping import static_tipping_load_N

ROOT = Path(__file__).resolve().parents[1]


def _operator_table() -> pd.DataFrame:
    text = (ROOT / "docs" / "operator_motions.md").read_text()
    lines = [ln for ln in text.splitlines() if ln.startswith("| ")]
    head = next(i for i, ln in enumerate(lines) if ln.startswith("| R (m) |"))
    cols = [c.strip() for c in lines[head].strip("|").split("|")]
    rows = []
    for ln in lines[head + 1:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if len(cells) != len(cols) or not cells[0][0].isdigit():
            break
        rows.append([float(c) for c in cells])
    return pd.DataFrame(rows, columns=cols).set_index("R (m)")


def test_static_column_is_the_closed_form(model):
    """Documentation check: the table's static column is the static moment balance (rounded)."""
    table = _operator_table()
    static = static_tipping_load_N(model, model.geometry.theta_at_radius(table.index.to_numpy())) / 1e3
    assert len(table) >= 8
    assert np.abs(table["static"].to_numpy() - static).max() < 0.051


def test_full_motion_point_is_the_shipped_default(tmp_path):
    """`crane-chart sweep --times 10 --directions up --radii 10 --motion full` on the shipped config gives the
    table's full 10 s up point at 10 m (within the search tolerance and rounding)."""
    table = _operator_table()
    out = tmp_path / "charts"
    r = subprocess.run(["crane-chart", "sweep", str(ROOT / "configs" / "coles930.yaml"), "--times", "10",
                        "--directions", "up", "--radii", "10", "--motion", "full", "--jobs", "1",
                        "--quiet", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out / "coles930" / "load_chart_full.csv")
    got = float(df.query("curve == 'dynamic'").tipping_load_kN.iloc[0])
    assert got == pytest.approx(table.loc[10.0, "full 10 s up"], abs=0.3)
