"""The measured tables of docs/operator_motions.md are those of the shipped default (the
config's boom theory): one cheap entry recomputed with the product's command. The full-motion
point at 10 m is the entry that tells the boom theories apart (94.5 kN second-order, 82.7 kN
linear; benchmarks/operator_motion_numbers.py computes the whole table)."""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from flexcrane_cli.charts.tipping import static_tipping_load_N
from tests.markdown_tables import numeric_table

ROOT = Path(__file__).resolve().parents[1]


def _operator_table() -> pd.DataFrame:
    cols, rows = numeric_table(ROOT / "docs" / "operator_motions.md", "R (m)")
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


# --- the pages moved out of the README (issue 18): their numbers, recomputed -----------------

DOCS = ROOT / "docs"


def _md_table(path: Path, first_header: str) -> pd.DataFrame:
    """The markdown table of ``path`` whose header row starts with ``| <first_header> |``."""
    lines = [ln for ln in path.read_text().splitlines() if ln.startswith("|")]
    head = next(i for i, ln in enumerate(lines) if ln.startswith(f"| {first_header} |"))
    cols = [c.strip() for c in lines[head].strip("|").split("|")]
    rows = []
    for ln in lines[head + 2:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if len(cells) != len(cols):
            break
        rows.append(cells)
    return pd.DataFrame(rows, columns=cols)


def test_the_coles930_chart_table_is_the_shipped_chart():
    """docs/reading_charts.md's table is charts/coles930/load_chart.csv rounded to 0.1 kN, its
    rated column the published rated chart (rated_chart.csv, envelope_kN)."""
    table = _md_table(DOCS / "reading_charts.md", "R (m)").set_index("R (m)")
    chart = pd.read_csv(ROOT / "charts" / "coles930" / "load_chart.csv", keep_default_na=False,
                        na_values=[""])
    rated = pd.read_csv(ROOT / "charts" / "coles930" / "rated_chart.csv", comment="#")
    kinds = {"full": "full", "start": "from_radius", "stop": "to_radius", "LMI stop": "lmi_stop"}
    curves = {"static": chart[chart.curve == "static"], "envelope": chart[chart.curve == "envelope"]}
    for col in table.columns:
        m = re.fullmatch(r"(full|start|stop|LMI stop)(?: (up|down))? (\d+) s", col)
        if m is None:
            continue
        kind = kinds[m.group(1)]
        direction = m.group(2) or {"from_radius": "up"}.get(kind, "down")
        curves[col] = chart[(chart.curve == "dynamic") & (chart.motion == kind)
                            & (chart.direction == direction) & (chart.motion_time_s == float(m.group(3)))]
    assert len(curves) == 12  # static, 10 dynamic curves, the envelope
    assert len(table) == len(curves["envelope"]) >= 10
    for r, row in table.iterrows():
        for col, rows in curves.items():
            want = float(rows.loc[rows.radius_m == float(r), "tipping_load_kN"].iloc[0])
            assert float(row[col]) == pytest.approx(want, abs=0.051), (r, col)
        env = curves["envelope"][curves["envelope"].radius_m == float(r)].iloc[0]
        assert float(row["rated"]) == float(rated.loc[rated.radius_m == float(r), "envelope_kN"].iloc[0])
        assert row["governing"] == env.governing_curve


def test_the_slewing_page_numbers(cfg, model):
    """docs/slewing.md: the static sector table is the closed form about every edge; the
    dynamic front column is the planar chart's 10 s up curve (the page says why)."""
    from flexcrane_cli.charts.slewing import footprint_from_config, parse_slew, static_sector_tipping_kN

    fp = footprint_from_config(cfg)
    static = _md_table(DOCS / "slewing.md", "R (m)")
    radii = np.array([float(c) for c in static.columns[1:]])
    theta = model.geometry.theta_at_radius(radii)
    names = {"front": "front", "rear": "rear", "left / right": "left", "360°": "360"}
    checked = 0
    for _, row in static.iterrows():
        key = next((v for k, v in names.items() if row.iloc[0].startswith(k)), None)
        if key is None:
            continue
        sector = parse_slew(key, fp)[0]
        want = static_sector_tipping_kN(model, fp, sector, theta)
        np.testing.assert_allclose(row.iloc[1:].astype(float), want, atol=0.051)
        checked += 1
    assert checked == 4
    text = (DOCS / "slewing.md").read_text()  # the first "| R (m) |" table is the static one
    dyn_text = text[text.index("| R (m) | front | rear | 360° |"):]
    dyn = _md_table_from_text(dyn_text, "R (m)")
    chart = pd.read_csv(ROOT / "charts" / "coles930" / "load_chart.csv")
    up10 = chart[(chart.curve == "dynamic") & (chart.direction == "up") & (chart.motion_time_s == 10)]
    for _, row in dyn.iterrows():
        want = float(up10.loc[up10.radius_m == float(row["R (m)"]), "tipping_load_kN"].iloc[0])
        assert float(row["front"]) == pytest.approx(want, abs=0.2)  # 2 × the 0.1 kN tolerance
        assert float(row["front"]) > float(row["rear"]) > float(row["360°"])


def _md_table_from_text(text: str, first_header: str) -> pd.DataFrame:
    lines = [ln for ln in text.splitlines() if ln.startswith("|")]
    cols = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = []
    for ln in lines[2:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if len(cells) != len(cols):
            break
        rows.append(cells)
    assert cols[0] == first_header
    return pd.DataFrame(rows, columns=cols)


def test_the_motion_profile_paragraph(cfg, model):
    """docs/simulate.md, "Motion profile": min F_A at 32.4 kN, 10 s up, of the cycloid, the
    trapezoid with the same 1 s ramps and with 0.5 s ramps, and the boom's share of the dip."""
    from flexcrane_cli.dynamics.simulate import settings_from_config, simulate

    text = (DOCS / "simulate.md").read_text().split("## Motion profile", 1)[1]

    def min_FA_kN(m, **kw):
        st = settings_from_config(cfg, motion_time_s=10.0, direction="up", load_kN=32.4, **kw)
        return float(simulate(m, st).F_A_N.min()) / 1e3

    cyc = min_FA_kN(model)
    trap = min_FA_kN(model, profile="trapezoidal")
    trap_half = min_FA_kN(model, profile="trapezoidal", ramp_s=0.5)
    share_trap = min_FA_kN(model.as_rigid(), profile="trapezoidal") - trap
    share_half = min_FA_kN(model.as_rigid(), profile="trapezoidal", ramp_s=0.5) - trap_half
    for quoted, got in (("+5.7 kN", trap), ("−0.08 kN", cyc), ("−5.6 kN", trap_half),
                        ("from 5.5 kN", share_trap), ("to\n9.5 kN", share_half)):
        assert quoted in text, quoted
        value = float(quoted.split()[-2].replace("−", "-").replace("+", ""))
        digits = 0.005 if "0.08" in quoted else 0.05
        assert got == pytest.approx(value, abs=digits), (quoted, got)


def test_the_model_in_short(model):
    """docs/model.md, "In short": the COLES 930 boom's reduced modes, mass and centre."""
    from flexcrane_cli.dynamics.modal import boom_frequency_table

    text = (DOCS / "model.md").read_text().split("## In short", 1)[1].split("\n## ", 1)[0]
    freq = boom_frequency_table(model).dropna(subset=["reduced_frequency_Hz"])
    by = {f: float(g.reduced_frequency_Hz.iloc[0]) for f, g in freq.groupby("family")}
    tip = sorted(freq[freq.family == "bending_tip_span"].reduced_frequency_Hz)
    quoted = {"1 axial\n  (86.2 Hz)": (by["axial"], 1), "1 foot-span (118.3 Hz)": (by["bending_foot_span"], 1),
              "(5.08, 25.06 Hz)": (tip[0], 2), "Boom mass 2149.5 kg": (model.boom.mass_kg, 1),
              "centre 8.715 m": (model.boom.first_moment_kg_m / model.boom.mass_kg, 3)}
    for q, (got, nd) in quoted.items():
        assert q in text, q
        assert f"{got:.{nd}f}" in q, (q, got)
    assert f"{tip[1]:.2f}" == "25.06"
