"""The rated chart (manufacturers' form) and the single rating basis (docs/reading_charts.md, "The rated chart")."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.charts.chart import STEP_RULE, rated_chart, rated_load_at, rating_basis
from flexcrane_cli.cli import app
from flexcrane_cli.config.messages import ConfigError
from flexcrane_cli.config.reading import parse_config
from flexcrane_cli.io.figures import rated_chart_figure

REPO = Path(__file__).resolve().parents[1]
G = 9.81
runner = CliRunner()


def _chart(radii, rated_kN, cap=None, validity=None, curve="envelope"):
    n = len(radii)
    return pd.DataFrame(dict(curve=curve, direction="", motion_time_s=np.nan, radius_m=radii,
                             tipping_load_kN=np.asarray(rated_kN, float) * 1.5,
                             rated_load_kN=rated_kN, governing_curve="dynamic 10 s up",
                             validity=validity or ["ok"] * n))


def test_step_rule_reads_the_next_larger_radius_and_never_interpolates():
    radii = [4.0, 6.0, 8.0, 10.0]
    rated = [90.0, 60.0, 40.0, 30.0]
    table = rated_chart(_chart(radii, rated), G)
    # at a listed radius: its own value (rounded down to 0.1 kN / 0.01 t)
    assert [rated_load_at(table, r, "envelope_kN") for r in radii] == rated
    # between two rows: the row of the larger radius, below the computed value at both ends
    assert rated_load_at(table, 6.5, "envelope_kN") == 40.0
    assert rated_load_at(table, 7.999, "envelope_kN") == 40.0
    assert rated_load_at(table, 4.001, "envelope_kN") == 60.0
    # outside the table: not rated (no extrapolation)
    assert np.isnan(rated_load_at(table, 3.9, "envelope_kN"))
    assert np.isnan(rated_load_at(table, 10.1, "envelope_kN"))
    # the interval each row covers is printed with it
    assert table.from_radius_m.iloc[1:].tolist() == radii[:-1] and np.isnan(table.from_radius_m.iloc[0])
    np.testing.assert_allclose(table.envelope_t, np.floor(np.array(rated) / G * 100) / 100)


def test_step_rule_on_a_non_monotone_curve():
    """A rating that rises with the radius (a dip of the dynamic curve at 6 m) is not carried
    upwards: every value holds over its whole interval, no value exceeds the computed rating at
    either end of its interval, and values never rise with the radius."""
    radii = np.array([4.0, 5.0, 6.0, 7.0, 8.0])
    rated = np.array([80.0, 70.0, 50.0, 65.0, 45.0])
    table = rated_chart(_chart(radii, rated), G)
    v = table.envelope_kN.to_numpy()
    assert np.all(np.diff(v) <= 0)
    assert v.tolist() == [80.0, 70.0, 50.0, 50.0, 45.0]
    for lo, hi in zip(radii[:-1], radii[1:]):
        for r in np.linspace(lo + 1e-6, hi, 5):
            w = rated_load_at(table, r, "envelope_kN")
            assert w <= rated[radii == lo][0] and w <= rated[radii == hi][0]
    assert table.envelope_limit.tolist()[3] == "rating at 6 m (smaller radius)"
    # the chart read just beyond 5 m: the 6 m row (50), not the 5 m row (70), which would
    # exceed the rating at 6 m; and beyond 6 m the carried-over 50, not the dip's 65
    assert rated_load_at(table, 5.0 + 1e-6, "envelope_kN") == 50.0
    assert rated_load_at(table, 6.5, "envelope_kN") == 50.0


def test_rounding_never_exceeds_the_computed_rating():
    rated = np.array([98.1, 61.29, 33.333, 24.44])
    table = rated_chart(_chart([4.0, 9.0, 13.0, 17.0], rated, cap=98.1), G, structural_limit_kN=98.1)
    assert np.all(table.envelope_kN <= rated + 1e-12) and np.all(rated - table.envelope_kN < 0.1)
    assert np.all(table.envelope_t * G <= rated + 1e-9)
    assert table.envelope_kN.iloc[0] == pytest.approx(98.1)  # not 98.0 by a float floor
    assert table.envelope_limit.iloc[0] == "structural limit"
    assert table.envelope_limit.iloc[1] == "tipping (dynamic 10 s up)"


def test_configuration_columns_and_flags():
    env = _chart([5.0, 10.0], [60.0, 30.0], validity=["ok", "large_swing"])
    dyn = _chart([5.0, 10.0], [60.0, 31.0], validity=["ok", "large_swing"], curve="dynamic")
    dyn["direction"], dyn["motion_time_s"] = "down", 10.0
    up = _chart([5.0, 10.0], [61.0, 30.0], curve="dynamic")
    up["direction"], up["motion_time_s"] = "up", 30.0
    static = _chart([5.0, 10.0], [70.0, 35.0], curve="static")
    table = rated_chart(pd.concat([static, dyn, up, env], ignore_index=True), G)
    assert [c for c in table.columns if c.endswith("_t")] == ["static_t", "up_30s_t", "down_10s_t", "envelope_t"]
    assert table.validity_flags.tolist() == ["", "down_10s: large_swing; envelope: large_swing"]
    fig = rated_chart_figure(table, dict(crane_name="X", rating_note="rated load = tipping load / 1.5",
                                         step_rule=STEP_RULE, flag_notes={"large_swing": "swing > 10°"}))
    cells = {(r, c): cell for (r, c), cell in fig.axes[0].tables[0].get_celld().items()}
    assert cells[(2, 2)].get_text().get_text().startswith("3.16 t *")  # 31 kN, flagged
    assert cells[(1, 2)].get_text().get_text() == "6.11 t\n60.0 kN"
    notes = next(t.get_text() for t in fig.texts if t.get_gid() == "rated_notes")
    assert "tipping load / 1.5" in notes and "step rule" in notes and "swing > 10°" in notes


def _config(**chart):
    data = yaml.safe_load((REPO / "configs/coles930.yaml").read_text())
    data["chart"].pop("safety_factor", None)
    data["chart"].update(chart)
    return data


def test_rating_basis_is_single():
    with pytest.raises(ConfigError) as exc:
        parse_config(_config(safety_factor=1.5, stability_percent=75))
    (line,) = exc.value.problems
    assert "chart.safety_factor" in line and "chart.stability_percent" in line and "not both" in line
    with pytest.raises(ConfigError) as exc:
        parse_config(_config())
    assert "chart.safety_factor: missing required key" in exc.value.problems[0]
    pct = rating_basis(parse_config(_config(stability_percent=75)).chart)
    assert pct["rule"] == "stability_percent" and pct["value"] == 75.0
    assert pct["text"] == "rated load = 75 % of the tipping load, at most 98.1 kN (structural limit)"
    fac = rating_basis(parse_config(_config(safety_factor=1.5)).chart)
    assert fac["text"].startswith("rated load = tipping load / 1.5")


def test_sweep_writes_rated_chart_with_its_basis(tmp_path):
    """A stability-percent basis reaches the CSVs, the manifest and the figure title."""
    path = tmp_path / "pct.yaml"
    path.write_text(yaml.safe_dump(_config(stability_percent=75)))
    res = runner.invoke(app, ["sweep", str(path), "--times", "10", "--directions", "up", "--radii",
                              "9,12,14", "--rigid", "--jobs", "1", "--quiet", "--chart-scale", "linear",
                              "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    d = tmp_path / "o" / "pct"
    text = (d / "rated_chart.csv").read_text()
    assert "# rating basis: rated load = 75 % of the tipping load" in text and "# step rule" in text
    table = pd.read_csv(d / "rated_chart.csv", comment="#")
    chart = pd.read_csv(d / "load_chart.csv")
    env = chart[chart.curve == "envelope"].set_index("radius_m")
    np.testing.assert_allclose(env.rated_load_kN, np.minimum(0.75 * env.tipping_load_kN, 98.1), rtol=1e-5)
    (basis,) = set(chart.rating_basis)
    assert basis == ("rated load = 75 % of the tipping load, at most 98.1 kN (structural limit); "
                     "envelope = lowest of static; luffing up in 10 s: full range, start at R")
    stepped = np.minimum.accumulate(env.rated_load_kN.to_numpy())
    np.testing.assert_allclose(table.envelope_kN, np.floor(stepped * 10 + 1e-9) / 10)
    import json

    man = json.loads((d / "manifest.json").read_text())
    assert man["rating_basis"] == {"rule": "stability_percent", "value": 75.0, "structural_limit_kN": 98.1,
                                   "text": basis, "covers": basis.split("lowest of ")[1]}
    assert (d / "rated_chart.png").read_bytes()[:4] == b"\x89PNG"


def test_bad_chart_scale(tmp_path):
    res = runner.invoke(app, ["sweep", "--chart-scale", "semilog", "--out", str(tmp_path)])
    assert res.exit_code == 2 and "--chart-scale" in res.output and "Traceback" not in res.output


def test_envelope_is_the_lowest_curve_at_every_radius(cfg, model):
    """assemble_chart's envelope (the "all motions" claim of the rated chart) is the lowest of
    the static and every dynamic tipping load at each radius, and names the curve that governs
    (found by mutation testing: an envelope taking the highest curve passed this file)."""
    from flexcrane_cli.charts.chart import assemble_chart
    from flexcrane_cli.charts.plan import BuiltCrane
    from flexcrane_cli.charts.tipping import static_tipping_load_N

    crane = BuiltCrane(cfg, model)
    radii = [8.0, 12.0, 16.0]
    static = static_tipping_load_N(model, model.geometry.theta_at_radius(np.array(radii))) / 1e3
    # 10 s up governs at 8 m, 30 s down at 12 m, the static curve at 16 m
    loads = {(10.0, "up"): static * [0.80, 0.95, 1.05], (30.0, "down"): static * [0.90, 0.85, 1.01]}
    rows = [dict(curve="dynamic", direction=d, motion_time_s=T, radius_m=r,
                 theta_deg=float(np.degrees(model.geometry.theta_at_radius(r))),
                 tipping_load_kN=float(w), validity="ok")
            for (T, d), ws in loads.items() for r, w in zip(radii, ws)]
    chart = assemble_chart(crane, rows)
    env = chart[chart.curve == "envelope"].set_index("radius_m")
    lowest = np.minimum(static, np.minimum(*loads.values()))
    np.testing.assert_allclose(env.tipping_load_kN.to_numpy(), lowest, rtol=1e-12)
    assert env.governing_curve.tolist() == ["dynamic 10 s up, full range",
                                            "dynamic 30 s down, full range", "static"]
