"""The slewing chart and commands (docs/slewing_motion.md): `simulate --motion slew`, `sweep
--slew-motion` (slew_chart.csv/png, the slewing curves in the envelope and the rated chart), the
chart values against fresh simulations, and bad input."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.charts.plan import BuiltCrane
from flexcrane_cli.charts.slew_chart import slew_point
from flexcrane_cli.cli import app
from flexcrane_cli.dynamics.slew_motion import build_slew_crane, slew_settings_from_config
from flexcrane_cli.dynamics.slew_simulate import simulate_slew_batch
from flexcrane_cli.geometry.footprint import footprint_from_config

REPO = Path(__file__).resolve().parents[1]
runner = CliRunner()
R_45 = 19.5 * math.cos(math.radians(45.0)) - 1.83


def _config(tmp_path, edit) -> Path:
    data = yaml.safe_load((REPO / "configs/coles930.yaml").read_text())
    edit(data)
    path = tmp_path / "crane.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_simulate_slew_writes_the_history(tmp_path):
    out = tmp_path / "run"
    res = runner.invoke(app, ["simulate", "configs/coles930.yaml", "--motion", "slew", "--radius",
                              "11.96", "--slew-from", "0", "--slew-to", "90", "--time", "10",
                              "--load", "30", "--rigid", "--out", str(out)])
    assert res.exit_code == 0, res.output
    df = pd.read_csv(out / "history.csv")
    for col in ("t_s", "psi_deg", "swing_radial_deg", "swing_tangential_deg", "rope_tension_N",
                *(f"margin_{e}_Nm" for e in ("front", "left", "rear", "right"))):
        assert col in df, col
    assert df.psi_deg.iloc[0] == 0.0 and df.psi_deg.iloc[-1] == pytest.approx(90.0)
    assert df.t_s.iloc[-1] == pytest.approx(15.0)  # 10 s slew + operator_motions.dwell_s
    assert (out / "slew.png").is_file()
    assert "stable" in res.output and "left  edge" in res.output


@pytest.mark.parametrize("args,key", [
    (["--motion", "slew", "--time", "10"], "--radius"),
    (["--motion", "slew", "--radius", "30", "--time", "10"], "--radius"),
    (["--motion", "slew", "--radius", "12", "--time", "2"], "--ramp"),
    (["--motion", "slew", "--radius", "12", "--time", "10", "--slew-to", "nan"], "--slew-to"),
    (["--radius", "12", "--slew-to", "90", "--motion", "full"], "--slew-to"),
])
def test_simulate_slew_bad_options(tmp_path, args, key):
    res = runner.invoke(app, ["simulate", "configs/coles930.yaml", *args, "--rigid", "--no-plots",
                              "--out", str(tmp_path / "x")])
    assert res.exit_code == 2, res.output
    assert key in res.output and "Traceback" not in res.output


def test_slewing_needs_the_superstructure_height(tmp_path):
    path = _config(tmp_path, lambda d: d["footprint"].pop("superstructure_cg_z_m"))
    res = runner.invoke(app, ["simulate", str(path), "--motion", "slew", "--radius", "12",
                              "--time", "10", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and "footprint.superstructure_cg_z_m" in res.output, res.output
    res = runner.invoke(app, ["sweep", str(path), "--slew-motion", "--rigid", "--quiet", "--out",
                              str(tmp_path / "o")])
    assert res.exit_code == 2 and "footprint.superstructure_cg_z_m" in res.output, res.output


def test_sweep_slew_motion_needs_a_slewing_section(tmp_path):
    path = _config(tmp_path, lambda d: d.pop("slewing"))
    res = runner.invoke(app, ["sweep", str(path), "--slew-motion", "--rigid", "--quiet", "--out",
                              str(tmp_path / "o")])
    assert res.exit_code == 2 and "--slew-motion: the config has no slewing section" in res.output


@pytest.fixture(scope="module")
def rigid_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("slew_sweep")
    res = runner.invoke(app, ["sweep", "configs/coles930.yaml", "--slew-motion", "--rigid",
                              "--radii", "6,14", "--times", "10", "--directions", "up", "--jobs",
                              "1", "--quiet", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out / "coles930"


def test_sweep_writes_the_slew_chart_beside_the_statics(rigid_sweep):
    df = pd.read_csv(rigid_sweep / "slew_chart.csv")
    assert set(df.curve) == {"static_slew_range", "static_360", "dynamic"}
    dyn = df[df.curve == "dynamic"]
    assert sorted(set(dyn.slew_time_s)) == [10.0, 20.0] and sorted(set(dyn.radius_m)) == [6.0, 14.0]
    static = df[df.curve == "static_slew_range"].set_index("radius_m").tipping_load_kN
    assert np.all(dyn.tipping_load_kN.to_numpy() < dyn.radius_m.map(static).to_numpy())
    assert np.allclose(dyn.ratio_to_static, dyn.tipping_load_kN / dyn.radius_m.map(static))
    # faster slews tip at lower loads, at every radius
    for r in (6.0, 14.0):
        at = dyn[dyn.radius_m == r].set_index("slew_time_s").tipping_load_kN
        assert at[10.0] < at[20.0]
    assert (rigid_sweep / "slew_chart.png").is_file()
    man = json.loads((rigid_sweep / "manifest.json").read_text())
    assert man["slewing_motion"]["from_to_deg"] == [0.0, 90.0]
    assert "slew_chart.csv" in man["files_sha256"]


def test_the_envelope_and_rated_chart_include_the_slewing_motion(rigid_sweep):
    chart = pd.read_csv(rigid_sweep / "load_chart.csv")
    assert {"slewing", "slewing_static"} <= set(chart.curve)
    for r, at in chart[chart.curve != "manufacturer"].groupby("radius_m"):
        env = at[at.curve == "envelope"].iloc[0]
        lowest = at[at.curve != "envelope"].tipping_load_kN.min()
        assert env.tipping_load_kN == pytest.approx(lowest)
    assert chart[chart.curve == "envelope"].governing_curve.str.startswith("slewing").all()
    text = (rigid_sweep / "rated_chart.csv").read_text()
    assert "slew_10s = slewing 0-90deg in 10 s" in text
    assert "envelope = lowest of: " in text and "; slewing 0-90deg at rest and in 20 s and 10 s" in text
    rated = pd.read_csv(rigid_sweep / "rated_chart.csv", comment="#")
    assert {"slew_10s_kN", "slew_20s_kN", "slewing_at_rest_kN"} <= set(rated.columns)
    assert np.all(rated.envelope_kN <= rated.slew_10s_kN + 1e-9)


def test_rigid_chart_value_tips_a_fresh_slew(cfg, rigid_sweep):
    """The stored rigid value: a fresh slew (full post-processing) at 0.999 × W stands about
    every edge, at 1.001 × W some edge's moment falls below zero."""
    df = pd.read_csv(rigid_sweep / "slew_chart.csv")
    row = df[(df.curve == "dynamic") & (df.radius_m == 14.0) & (df.slew_time_s == 10.0)].iloc[0]
    crane = BuiltCrane.build(cfg, rigid=True)
    cr = build_slew_crane(crane.run_model, footprint_from_config(cfg), 14.0, cfg)
    st = slew_settings_from_config(cfg, 14.0, 10.0, dwell_s=row.dwell_s)
    W = row.tipping_load_kN
    lo, hi = simulate_slew_batch(cr, st, [0.999 * W, 1.001 * W])
    assert lo.margins_Nm.min() > 0 > hi.margins_Nm.min()


def test_flexible_chart_value_brackets_the_tipping_load(cfg):
    """A flexible chart point (a short slew, tolerance 0.25 kN): the published value is the
    bracket's safe end; a fresh run there stands, one at its high end tips; the flexible boom's
    value lies within 5 % of the rigid one (measured: +0.4 % here; −1.8 % for the 10 s slew at
    11.96 m)."""
    crane = BuiltCrane.build(cfg)
    slew = (0.0, math.pi / 2)
    p = slew_point(crane, 14.0, 6.0, slew, 0.25, settings_overrides=dict(dwell_s=0.0))
    rigid = slew_point(BuiltCrane.build(cfg, rigid=True), 14.0, 6.0, slew, 0.25,
                       settings_overrides=dict(dwell_s=0.0))
    W = p["tipping_load_kN"]
    assert 0 < p["bracket_kN"] <= 0.25
    cr = build_slew_crane(crane.run_model, footprint_from_config(cfg), 14.0, cfg,
                          cfg.slewing.lateral_modes)
    st = slew_settings_from_config(cfg, 14.0, 6.0, dwell_s=p["dwell_s"])
    lo, hi = simulate_slew_batch(cr, st, [W, W + p["bracket_kN"]])
    assert lo.margins_Nm.min() > 0 > hi.margins_Nm.min()
    assert W != rigid["tipping_load_kN"] and abs(W / rigid["tipping_load_kN"] - 1) < 0.05


def _doc_rows(first_cell: str) -> list[list[str]]:
    """The rows of the table in docs/slewing_motion.md whose header starts with first_cell."""
    lines = [ln for ln in (REPO / "docs/slewing_motion.md").read_text().splitlines()
             if ln.startswith("| ")]
    head = next(i for i, ln in enumerate(lines) if ln.startswith(f"| {first_cell} |"))
    rows = []
    for ln in lines[head + 1:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        if not cells[0][:1].isdigit():
            break
        rows.append(cells)
    return rows


def _kN(cell: str) -> float:
    return float(cell.split()[0])


def test_doc_numbers_of_the_issue_case(cfg, model):
    """docs/slewing_motion.md §7: θ = 45°, slew 0 → 90°, 1.5 s ramps, 5 s at rest, rigid boom:
    the static and dynamic tipping loads over the side (the 5 s and the chart's one-period
    dwell give the same rigid values)."""
    from flexcrane_cli.charts.slewing import Sector, static_sector_tipping_kN

    text = (REPO / "docs/slewing_motion.md").read_text()
    static = static_sector_tipping_kN(model, footprint_from_config(cfg),
                                      Sector("side", math.pi / 2, math.pi / 2),
                                      model.geometry.theta_at_radius(np.array([R_45])))[0]
    assert f"**{static:.2f} kN**" in text
    crane = BuiltCrane.build(cfg, rigid=True)
    cr = build_slew_crane(crane.run_model, footprint_from_config(cfg), R_45, cfg)
    rows = {r[0]: r for r in _doc_rows("slew time")}
    for T in (20.0, 10.0):
        st = slew_settings_from_config(cfg, R_45, T)
        assert (st.ramp_s, st.dwell_s) == (1.5, 5.0)
        t, M = simulate_slew_batch(cr, st, [10.0, 20.0], margins_only=True)
        slope = (M[1] - M[0]) / 10.0
        with np.errstate(divide="ignore", invalid="ignore"):
            W = np.where(slope < 0, -(M[0] - 10.0 * slope) / slope, np.inf).min()
        doc = _kN(rows[f"{T:g} s"][1])
        assert W == pytest.approx(doc, abs=0.006)
        chart = slew_point(crane, R_45, T, (0.0, math.pi / 2), 0.1)["tipping_load_kN"]
        assert chart == pytest.approx(doc, abs=0.006)
        assert rows[f"{T:g} s"][2] == f"{100 * (doc / static - 1):.1f} %".replace("-", "−")


def test_doc_chart_table_rigid_and_static_columns(cfg, model):
    """docs/slewing_motion.md §7 chart table: the static column at every radius (closed form)
    and the rigid columns at the smallest and largest radius (the chart's own search)."""
    from flexcrane_cli.charts.slewing import Sector, static_sector_tipping_kN

    rows = _doc_rows("R (m)")
    radii = np.array([float(r[0]) for r in rows])
    static = static_sector_tipping_kN(model, footprint_from_config(cfg),
                                      Sector("range", 0.0, math.pi / 2),
                                      model.geometry.theta_at_radius(radii))
    assert np.abs(np.array([_kN(r[1]) for r in rows]) - static).max() < 0.051
    crane = BuiltCrane.build(cfg, rigid=True)
    for r in (rows[0], rows[-1]):
        for col, T in ((2, 20.0), (3, 10.0)):
            W = slew_point(crane, float(r[0]), T, (0.0, math.pi / 2), 0.1)["tipping_load_kN"]
            assert W == pytest.approx(_kN(r[col]), abs=0.051)


def test_bad_slewing_section_is_one_line(tmp_path):
    path = _config(tmp_path, lambda d: d["slewing"].update(times_s=[2.0, 10.0]))
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2, res.output
    assert ("slewing.times_s[0]: 2: must be longer than its two ramps of slewing.ramp_s = 1.5 s"
            in res.output) and "Traceback" not in res.output


def test_simulate_names_every_motion_it_accepts(tmp_path):
    res = runner.invoke(app, ["simulate", "configs/coles930.yaml", "--motion", "sideways",
                              "--time", "10", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert ("--motion: 'sideways': allowed: full, from_radius, to_radius, lmi_stop, slew, "
            "lift_off") in res.output
    assert not (tmp_path / "x").exists()
