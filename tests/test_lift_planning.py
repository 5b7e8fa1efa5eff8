"""What a lift planner asks next (issue 20, docs/lift_planning.md): the outrigger table and
ground pressure of a sweep, ``lift-check`` and its verdicts, the rating presets of the
standards, the manufacturer's table (boom angle, hook height, boom lengths) and the range
diagram."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

import flexcrane_cli as fc
from flexcrane_cli.cli import app

REPO = Path(__file__).resolve().parents[1]
COLES = REPO / "configs" / "coles930.yaml"
runner = CliRunner()


def _config(tmp_path, name="lp", **chart) -> Path:
    """The COLES 930 with two luffing definitions (quick) and chart overrides."""
    data = yaml.safe_load(COLES.read_text())
    data["chart"]["covered_motions"] = ["full", "to_radius"]
    data["chart"].update(chart)
    for k, v in list(data["chart"].items()):
        if v is None:
            data["chart"].pop(k)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


# --- sweep --outriggers ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("outriggers")
    path = _config(tmp)
    res = runner.invoke(app, ["sweep", str(path), "--rigid", "--times", "10", "--radii", "8,12",
                              "--jobs", "1", "--quiet", "--outriggers", "--report",
                              "--out", str(tmp / "out")])
    assert res.exit_code == 0, res.output
    return tmp / "out" / "lp"


def test_sweep_writes_the_outrigger_table_figure_and_report(swept):
    names = {p.name for p in swept.iterdir()}
    assert {"outrigger_loads.csv", "outrigger_loads.png", "range_diagram.png", "report.html"} <= names
    df = pd.read_csv(swept / "outrigger_loads.csv")
    rated = pd.read_csv(swept / "rated_chart.csv", comment="#").set_index("radius_m")
    assert set(df.sector) == {"front", "left", "rear", "right", "360"}
    assert set(df.curve) == {"static", "dynamic", "envelope"}
    assert set(df[df.curve == "dynamic"].motion) == {"full", "to_radius"}
    for (s, r), g in df.groupby(["sector", "radius_m"]):
        assert (g.load_kN <= rated.envelope_kN[r] + 1e-9).all()  # never above the chart's rating
        env, st = g[g.curve == "envelope"].iloc[0], g[g.curve == "static"].iloc[0]
        if st.status == "ok":
            assert env.max_pad_force_kN >= st.max_pad_force_kN - 1e-9
            assert env.max_pad_force_kN == pytest.approx(g[g.status == "ok"].max_pad_force_kN.max())
    ok = df[df.status == "ok"]
    # 0.5 m x 0.5 m under every pad (configs/coles930.yaml): pressure = force / area, and the
    # square mat for 200 kPa: side = sqrt(F / p)
    np.testing.assert_allclose(ok.max_pressure_kPa, ok.max_pad_force_kN / 0.25, rtol=1e-5)
    np.testing.assert_allclose(ok.required_mat_side_m, np.sqrt(ok.max_pad_force_kN / 200.0), rtol=1e-5)
    assert set(ok.ground) == {"exceeds the allowed pressure"}  # the floats alone are too small
    front = df[(df.sector == "front") & (df.curve == "static")]
    assert (front.load_basis == "rated_chart.csv").all()  # over the front: the chart's rating
    man = json.loads((swept / "manifest.json").read_text())
    assert man["outrigger_loads"]["support"] == "equal_stiffness"
    assert "outrigger_loads.csv" in man["files_sha256"]
    html = (swept / "report.html").read_text()
    assert "Outrigger pad forces and ground pressure" in html
    assert 'alt="outrigger_loads.png"' in html and 'alt="range_diagram.png"' in html


def test_outrigger_static_rows_are_the_closed_form_at_rest(swept):
    """The static rows: the largest pad force over the sector from the pads at rest at the
    row's load (a 0.1° grid of the same pads; the closed form may only lie above it by the
    grid's resolution)."""
    from flexcrane_cli.charts.outriggers import static_pad_forces_N
    from flexcrane_cli.charts.slewing import footprint_from_config, standard_sectors
    from flexcrane_cli.model.pads import pad_support_from_config

    crane = fc.load_crane(swept.parent.parent / "lp.yaml", rigid=True)
    cfg, model = crane.cfg, crane.built.model
    fp, sup = footprint_from_config(cfg), pad_support_from_config(cfg)
    df = pd.read_csv(swept / "outrigger_loads.csv")
    for _, row in df[(df.curve == "static") & (df.status == "ok")].iterrows():
        s = standard_sectors(fp)[row.sector]
        grid = np.linspace(s.lo_rad, s.hi_rad, int(math.degrees(s.hi_rad - s.lo_rad) / 0.1) + 2)
        F = static_pad_forces_N(model, fp, sup, math.radians(row.theta_deg), row.load_kN, grid)
        assert row.max_pad_force_kN == pytest.approx(np.nanmax(F) / 1e3, rel=1e-5)


def test_outriggers_need_a_footprint(tmp_path):
    res = runner.invoke(app, ["sweep", str(REPO / "configs" / "demo_rear_pull.yaml"), "--rigid",
                              "--outriggers", "--quiet", "--out", str(tmp_path)])
    assert res.exit_code == 2, res.output
    (line,) = [ln for ln in res.output.splitlines() if ln.strip()]
    assert "--outriggers" in line and "footprint" in line and "Traceback" not in res.output


# --- lift-check ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def rated_at_10m(tmp_path_factory):
    """The crane (rigid), its chart at 10 m for a 10 s motion and the published values there."""
    path = _config(tmp_path_factory.mktemp("lift"))
    crane = fc.load_crane(path, rigid=True)
    chart = crane.chart(times_s=[10.0], radii_m=[10.0])
    env = chart.envelope.iloc[0]
    return path, crane, float(chart.rated.envelope_kN.iloc[0]), float(env.tipping_load_kN)


def test_lift_check_on_the_rated_load_is_go(rated_at_10m):
    """The published rated load at a chart radius: GO (exit 0), its utilisation just under
    100 % (the published value is rounded down), the governing case the chart's own envelope
    (the same tipping load: the slew-range path at ψ = 0 is the planar chart's)."""
    path, _, rated, tipping = rated_at_10m
    args = ["lift-check", str(path), "--rigid", "--load", f"{rated}", "--radius", "10",
            "--luffing-time", "10", "--json"]
    res = runner.invoke(app, args)  # on the crane's 0.5 m floats alone: the ground fails
    assert res.exit_code == 3, res.output
    (why,) = json.loads(res.output)["reasons"]
    assert why.startswith("ground pressure") and "above the allowed 200 kPa" in why
    res = runner.invoke(app, args + ["--mat-size", "1.2"])  # this lift's mats: 1.2 m x 1.2 m
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["verdict"] == "GO" and out["go"] is True
    assert 99.0 < out["utilisation_percent"] <= 100.0
    assert out["governing"]["tipping_load_kN"] == pytest.approx(tipping, rel=1e-6)
    assert out["stability_margin"] == pytest.approx(tipping / rated, rel=1e-6)
    pad = out["largest_pad"]
    assert pad["pad"] in ("front_right", "front_left", "rear_left", "rear_right")
    assert pad["pressure_kPa"] == pytest.approx(pad["force_kN"] / 1.44, rel=1e-6)
    assert pad["pressure_kPa"] < 200.0
    assert pad["required_mat_side_m"] == pytest.approx(math.sqrt(pad["force_kN"] / 200.0))


def test_lift_check_above_the_tipping_load_is_no_go(rated_at_10m):
    """1.01 × the tipping load: NO-GO (exit 3), the crane tips, named on the screen."""
    path, _, _, tipping = rated_at_10m
    res = runner.invoke(app, ["lift-check", str(path), "--rigid", "--load", f"{1.01 * tipping}",
                              "--radius", "10", "--luffing-time", "10"])
    assert res.exit_code == 3, res.output
    assert "lift check: NO-GO" in res.output and "the crane tips" in res.output
    assert "stability   the lowest tipping load is 0.99 x the load" in res.output


def test_the_hook_block_moves_the_verdict(rated_at_10m):
    """0.5 kN under the rating: GO; the same load with a 1 kN hook block (the standards count
    it as load): NO-GO; with 0.3 kN of slings and rigging it stays GO."""
    _, crane, rated, _ = rated_at_10m
    args = dict(radius_m=10.0, luffing_time_s=10.0, mat_size_m=1.5)
    assert crane.lift_check(rated - 0.5, **args).verdict == "GO"
    heavy = crane.lift_check(rated - 0.5, hook_block_kN=1.0, **args)
    assert heavy.verdict == "NO-GO" and heavy.exit_code == 3
    assert heavy.plan.total_kN == pytest.approx(rated + 0.5)
    assert crane.lift_check(rated - 0.5, slings_kN=0.2, rigging_kN=0.1, **args).go


def test_lift_file_and_bad_input(rated_at_10m, tmp_path):
    """A lift file, overridden by an option; bad values: exit 2, one line naming the option or key."""
    path, _, rated, _ = rated_at_10m
    lift = tmp_path / "lift.yaml"
    lift.write_text(yaml.safe_dump(dict(load_kN=rated + 5, hook_block_kN=0.0, radius_m=10,
                                        luffing_time_s=10, description="test lift",
                                        mat_size_m=[1.5, 1.2], allowed_pressure_kPa=300)))
    res = runner.invoke(app, ["lift-check", str(path), "--rigid", "--lift", str(lift), "--json",
                              "--load", f"{rated - 1}"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["description"] == "test lift" and out["largest_pad"]["allowed_pressure_kPa"] == 300
    assert out["largest_pad"]["pressure_kPa"] == pytest.approx(out["largest_pad"]["force_kN"] / 1.8)
    for args, words in ((["--load", "-3", "--radius", "10"], "--load"),
                        (["--load", "10", "--radius", "40"], "--radius"),
                        (["--load", "10", "--radius", "10", "--slew", "front,rear"], "--slew"),
                        (["--load", "10", "--radius", "10", "--slew-time", "10"], "--slew-time"),
                        (["--load", "10", "--radius", "10", "--mat-size", "0"], "--mat-size"),
                        (["--load", "10", "--radius", "10", "--mat-size", "1x2x3"], "--mat-size"),
                        (["--load", "10", "--radius", "10", "--allowed-pressure", "-5"],
                         "--allowed-pressure"),
                        (["--load", "10", "--radius", "10", "--hook-block", "x"], "--hook-block"),
                        (["--load", "10", "--radius", "10", "--luffing-time", "0"], "--luffing-time")):
        res = runner.invoke(app, ["lift-check", str(path), *args])
        lines = [ln for ln in res.output.splitlines() if ln.strip()]
        assert res.exit_code == 2 and len(lines) == 1 and words in lines[0], res.output
        assert lines[0].startswith("error: ") and "Traceback" not in res.output
    lift.write_text("load_kN: 10\nradius: 10\n")
    res = runner.invoke(app, ["lift-check", str(path), "--lift", str(lift)])
    assert res.exit_code == 2 and "radius: unknown key of a lift" in res.output, res.output


# --- rating presets ------------------------------------------------------------------------
@pytest.mark.parametrize("preset, factor", [("asme_b30_5_outriggers", 0.85),
                                            ("asme_b30_5_crawler", 0.75),
                                            ("paper_manufacturer_1_5", 1 / 1.5)])
def test_rating_preset_static_column(tmp_path, preset, factor):
    """ASME B30.5 on outriggers: 85 % of the static tipping load in the static column (crawler
    75 %, the paper's manufacturer / 1.5); the chart prints the preset's source."""
    from flexcrane_cli.charts.chart import assemble_chart, rated_chart, rating_basis
    from flexcrane_cli.charts.plan import BuiltCrane
    from flexcrane_cli.config.reading import load_config

    cfg = load_config(_config(tmp_path, rating_preset=preset, safety_factor=None,
                              structural_limit_kN=None))
    chart = assemble_chart(BuiltCrane.build(cfg, rigid=True), [])  # the static curve
    static = chart[chart.curve == "static"]
    np.testing.assert_allclose(static.rated_load_kN, factor * static.tipping_load_kN, rtol=1e-12)
    table = rated_chart(chart, cfg.gravity_m_s2)
    np.testing.assert_allclose(table.static_kN, np.floor(np.minimum.accumulate(
        factor * static.tipping_load_kN.to_numpy()) * 10 + 1e-9) / 10)
    text = rating_basis(cfg.chart)["text"]
    assert ("ASME B30.5 §5-1.1.1" in text) == preset.startswith("asme")
    assert all(b.startswith(text) for b in set(chart.rating_basis))  # printed on the chart
    assert (f"{round(100 * factor)} %" in text) if preset.startswith("asme") else ("/ 1.5" in text)


def test_rating_preset_and_a_factor_conflict(tmp_path):
    from flexcrane_cli.config.messages import ConfigError
    from flexcrane_cli.config.reading import load_config

    with pytest.raises(ConfigError) as exc:
        load_config(_config(tmp_path, rating_preset="asme_b30_5_outriggers"))  # + safety_factor 1.5
    (line,) = exc.value.problems
    assert line.startswith("chart.safety_factor: 1.5: given with chart.rating_preset")


# --- the manufacturer's table --------------------------------------------------------------
def test_rated_chart_boom_angle_and_hook_height(swept):
    """rated_chart.csv: the boom angle and the hook height (boom head above the jack contacts)
    per radius, from the geometry by hand: R = x_A0 + L cos θ − x_S, h = y_A0 + L sin θ − y_g."""
    table = pd.read_csv(swept / "rated_chart.csv", comment="#")
    assert list(table.columns[:4]) == ["radius_m", "from_radius_m", "boom_angle_deg", "hook_height_m"]
    L, xA0, yA0, xS, yg = 19.5, 0.0, 0.805, 1.83, -1.77  # configs/coles930.yaml
    th = np.arccos((table.radius_m + xS - xA0) / L)
    np.testing.assert_allclose(table.boom_angle_deg, np.degrees(th), rtol=1e-5)  # %.6g
    np.testing.assert_allclose(table.hook_height_m, yA0 + L * np.sin(th) - yg, rtol=1e-5)
    assert "# boom_angle_deg, hook_height_m:" in (swept / "rated_chart.csv").read_text()


def test_family_table_over_boom_lengths():
    """The demo family over three boom lengths: family_rated_t.csv is radius rows x boom
    columns with each member's rated load, boom angle and hook height (R = L cos θ + 0.4 m
    for the demo crane), blank where a member does not reach; the printed table fits."""
    from flexcrane_cli.charts.chart import assemble_chart
    from flexcrane_cli.charts.plan import BuiltCrane
    from flexcrane_cli.config.family import load_any
    from flexcrane_cli.io.family_summary import family_summary, family_table_figure, varies_boom
    from tests.test_figure_layout import STAMP, assert_fits

    members = []
    for name, cfg in load_any(REPO / "configs" / "demo_boom_lengths_family.yaml"):
        chart = assemble_chart(BuiltCrane.build(cfg, rigid=True), [])
        members.append((name.split("/", 1)[1], {"boom_length": name[-3:]}, chart, cfg))
    assert varies_boom(members)
    _, table = family_summary(members)
    for label, _, chart, cfg in members:
        L = cfg.boom.length_m
        rows = table[table[f"{label}_t"].notna()]
        assert sorted(rows.radius_m) == sorted(cfg.chart.radii_m)
        th = np.arccos((rows.radius_m - 0.4) / L)
        np.testing.assert_allclose(rows[f"{label}_boom_angle_deg"], np.degrees(th), rtol=1e-9)
        np.testing.assert_allclose(rows[f"{label}_hook_height_m"], 2.2 + L * np.sin(th), rtol=1e-9)
    assert table["boom_length-17m_t"].isna().any()  # 22 m is beyond the 17 m boom
    assert_fits(family_table_figure("demo-boom-lengths", table, members, dict(STAMP)))


def test_new_figures_fit(swept):
    """The range diagram and the outrigger figure: nothing drawn outside the canvas."""
    from flexcrane_cli.charts.outrigger_table import figure_meta
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.io.outrigger_figures import outrigger_figure
    from flexcrane_cli.io.range_diagram import range_diagram_figure
    from tests.test_figure_layout import STAMP, assert_fits

    cfg = load_config(swept.parent.parent / "lp.yaml")
    chart = pd.read_csv(swept / "load_chart.csv", keep_default_na=False, na_values=[""])
    assert_fits(range_diagram_figure(cfg, chart, None, dict(STAMP)))
    df = pd.read_csv(swept / "outrigger_loads.csv", keep_default_na=False, na_values=[""])
    crane = fc.load_crane(swept.parent.parent / "lp.yaml", rigid=True)
    assert_fits(outrigger_figure(df, dict(STAMP, **figure_meta(crane.built, df))))


@pytest.mark.parametrize("pads, key", [
    (dict(bearing_size_m=[0.5, 0.0]), "pads.bearing_size_m"),
    (dict(bearing_size_m=None, bearing_sizes_m=[[0.5, 0.5]] * 3), "pads.bearing_sizes_m"),
    (dict(allowed_pressure_kPa=0), "pads.allowed_pressure_kPa"),
    (dict(allowed_pressure_kPa="firm"), "pads.allowed_pressure_kPa"),
    (dict(support="given_stiffness"), "pads.stiffness_N_per_m"),
    (dict(support="on_sand"), "pads.support")])
def test_bad_pads_section(tmp_path, pads, key):
    """A bad mat size, allowed pressure or support in the config: one line naming the key, exit 2."""
    data = yaml.safe_load(COLES.read_text())
    data["pads"] = {k: v for k, v in dict(data["pads"], **pads).items() if v is not None}
    path = tmp_path / "badpads.yaml"
    path.write_text(yaml.safe_dump(data))
    res = runner.invoke(app, ["validate", str(path)])
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output
    (line,) = [ln for ln in lines if "error" in ln]
    assert key in line, res.output


def test_outrigger_table_slewing_rows(tmp_path):
    """``sweep --slew-motion --outriggers``: the slew's rows (its own sector, per slew time) are
    the largest pad force over the slew at the sector's load. Bookkeeping against the Python
    front door's slew at the same load, range and time (the same edge-moment path; with a dwell
    longer than the swing period both runs are the same run); the slew's pad-force physics is
    tests/test_pad_forces.py::test_slew_run_pads_balance_its_resultant."""
    from flexcrane_cli.charts.outrigger_table import outrigger_table

    data = yaml.safe_load(_config(tmp_path).read_text())
    data["operator_motions"] = dict(data.get("operator_motions") or {}, dwell_s=20.0)
    path = tmp_path / "slewpads.yaml"
    path.write_text(yaml.safe_dump(data))
    crane = fc.load_crane(path, rigid=True)
    chart = pd.DataFrame(dict(curve=["slewing"], motion=["slew"], direction=["0-90deg"],
                              motion_time_s=[10.0], radius_m=[10.0]))
    df = outrigger_table(crane.built, chart, [10.0], [20.0], slew="front")
    slew = df[df.curve == "slewing"]
    (row,) = [r for _, r in slew.iterrows()]
    assert row.sector == "slew 0-90deg" and row.motion_time_s == 10.0 and row.status == "ok"
    sim = crane.slew(10.0, 10.0, float(row.load_kN), slew_from_deg=0.0, slew_to_deg=90.0)
    F = sim.pad_forces_N
    i, k = np.unravel_index(int(np.argmax(F)), F.shape)
    assert row.max_pad_force_kN == pytest.approx(F[i, k] / 1e3, rel=1e-9)
    assert row.max_pad == ("front_right", "front_left", "rear_left", "rear_right")[k]
    assert row.psi_at_max_deg == pytest.approx(math.degrees(sim.result.psi[i]), abs=1e-9)
    env = df[(df.curve == "envelope") & (df.sector == "slew 0-90deg")].iloc[0]
    assert env.governing_curve == "slewing 0-90deg in 10 s"
