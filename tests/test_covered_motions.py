"""The default chart covers the motions an operator makes (issue 16, docs/operator_motions.md
"What the default chart covers"): the shipped charts hold for every covered motion at the
published rated load, their envelope is the lowest of their curves, the labels say what is
covered, and one rated load is quoted everywhere."""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.api import load_crane, run_settings
from flexcrane_cli.charts.chart import curve_name
from flexcrane_cli.charts.coverage import definition_labels
from flexcrane_cli.cli import app
from flexcrane_cli.config.description import MOTION_DEFINITIONS
from flexcrane_cli.config.messages import ConfigError
from flexcrane_cli.config.reading import load_config, parse_config
from flexcrane_cli.dynamics.motion import MOTION_DIRECTION, MOTION_KINDS
from flexcrane_cli.dynamics.simulate import simulate_rows
from flexcrane_cli.io.report import build_report

REPO = Path(__file__).resolve().parents[1]
SHIPPED = {"coles930": "configs/coles930.yaml", "demo_rear_pull": "configs/demo_rear_pull.yaml"}
# the re-simulated sample (every radius and time: benchmarks/check_shipped_charts.py)
SAMPLE_RADII_M = {"coles930": (7.0, 12.0, 17.0), "demo_rear_pull": (12.0, 17.0, 22.0)}
FAMILY = sorted((REPO / "charts" / "coles930-variants").glob("*/load_chart.csv"))


def published(folder: Path):
    chart = pd.read_csv(folder / "load_chart.csv", keep_default_na=False, na_values=[""])
    rated = pd.read_csv(folder / "rated_chart.csv", comment="#")
    manifest = json.loads((folder / "manifest.json").read_text())
    return chart, rated, manifest


def covered_runs(manifest: dict, cfg) -> list[tuple[str, float, str]]:
    """(definition, motion time, direction) of every curve the chart says it covers: the
    manifest's motion definitions, the config's directions for the full-range motion. A
    definition the config leaves out is not in the manifest, so it is not re-simulated."""
    s = manifest["settings"]
    return [(m, float(T), d) for m in s["motion_definitions"] for T in s["motion_times_s"]
            for d in (s["directions"] if m == "full" else [MOTION_DIRECTION[m]])]


def lowest_F_A_N(crane, runs, load_kN: float, radius_m: float) -> list[float]:
    """Fresh runs (the settings of ``crane-chart simulate``: api.run_settings) of each motion at
    R with the load: the lowest F_A over the part of the run the chart covers (θ ≥ θ_R: the
    whole run of an operator motion, which never goes below θ_R)."""
    rows = [run_settings(crane, T, load_kN, d, motion=m, radius_m=None if m == "full" else radius_m)
            for m, T, d in runs]
    theta_R = float(crane.model.geometry.theta_at_radius(radius_m)) - 1e-9
    out = []
    for (m, _, _), (_, th, FA) in zip(runs, simulate_rows(crane.model, rows, jack_only=True)):
        assert m == "full" or th.min() >= theta_R  # the operator motion stays at θ ≥ θ_R
        out.append(float(FA[th >= theta_R].min()))
    return out


def check_envelope(chart: pd.DataFrame, labels: dict) -> None:
    """The envelope at each radius is the lowest of the static and every dynamic curve there,
    and its governing curve is that lowest one."""
    for r, env in chart[chart.curve == "envelope"].set_index("radius_m").iterrows():
        curves = chart[(chart.radius_m == r) & chart.curve.isin(["static", "dynamic"])]
        k = curves.tipping_load_kN.astype(float).idxmin()
        assert env.tipping_load_kN == curves.tipping_load_kN.min()
        assert env.governing_curve == curve_name(curves.loc[k], labels)


def check_rated_columns(chart: pd.DataFrame, rated: pd.DataFrame, definitions) -> None:
    """Each luffing column of the rated chart, recomputed from the load chart: the lowest rated
    load over every definition at that time and direction, never above static, step rule,
    rounded down."""
    by_r = lambda rows: rows.groupby("radius_m").rated_load_kN.min()  # noqa: E731
    static = by_r(chart[chart.curve == "static"])
    for (d, T), rows in chart[chart.curve == "dynamic"].groupby(["direction", "motion_time_s"]):
        assert set(rows.motion) == {m for m in definitions if MOTION_DIRECTION.get(m, d) == d}
        lowest = np.minimum(by_r(rows), static)
        want = np.floor(np.minimum.accumulate(lowest.to_numpy()) * 10 + 1e-9) / 10
        np.testing.assert_allclose(rated[f"{d}_{T:g}s_kN"], want, atol=1e-9)
    assert np.all(rated.envelope_kN <= rated.static_kN)


def test_config_and_dynamics_name_the_same_definitions():
    assert MOTION_DEFINITIONS == MOTION_KINDS
    assert load_config(None).chart.covered_motions == list(MOTION_KINDS)


@pytest.mark.parametrize("value, words", [(["full", "spin"], "chart.covered_motions[1]: 'spin': must be one of"),
                                          (["full", "full"], "chart.covered_motions[1]: 'full': listed twice"),
                                          ([], "chart.covered_motions: []: must list at least 1"),
                                          ("full", "chart.covered_motions: 'full': expected a list")])
def test_covered_motions_bad_values_are_one_line_each(value, words):
    data = yaml.safe_load((REPO / SHIPPED["coles930"]).read_text())
    data["chart"]["covered_motions"] = value
    with pytest.raises(ConfigError) as exc:
        parse_config(data)
    (line,) = exc.value.problems
    assert line.startswith(words), line


@pytest.mark.parametrize("folder", [REPO / "charts" / n for n in SHIPPED] + [f.parent for f in FAMILY],
                         ids=lambda p: p.name)
def test_envelope_is_the_lowest_curve_and_names_it(folder):
    chart, rated, manifest = published(folder)
    dyn = chart[chart.curve == "dynamic"]
    # the chart holds exactly the curves the manifest says it covers
    assert sorted(set(dyn.motion), key=MOTION_KINDS.index) == manifest["settings"]["motion_definitions"]
    labels = definition_labels()  # the LMI stop's ramp as the manifest names it
    labels["lmi_stop"] = re.search(r"LMI stop [\d.]+ s", manifest["settings"]["envelope_covers"])[0]
    check_envelope(chart, labels)
    assert rated.envelope_kN.notna().all()


@pytest.mark.parametrize("name", list(SHIPPED))
def test_every_rated_column_takes_every_covered_curve(name):
    """rated_chart.csv against load_chart.csv (:func:`check_rated_columns`)."""
    chart, rated, manifest = published(REPO / "charts" / name)
    check_rated_columns(chart, rated, manifest["settings"]["motion_definitions"])


@pytest.fixture(scope="module", params=list(SHIPPED))
def shipped(request):
    name = request.param
    chart, rated, manifest = published(REPO / "charts" / name)
    crane = load_crane(REPO / SHIPPED[name])
    return name, crane, chart, rated.set_index("radius_m"), manifest


def test_published_rated_load_holds_for_every_covered_motion(shipped):
    """At the published rated load (rated_chart.csv, envelope_kN), a fresh run of every covered
    motion at every motion time keeps F_A > 0 (sampled radii); at 1.01 x the published envelope
    tipping load, at least one covered motion tips (the governing one is tried first)."""
    name, crane, chart, rated, manifest = shipped
    runs = covered_runs(manifest, crane.cfg)
    env = chart[chart.curve == "envelope"].set_index("radius_m")
    for r in SAMPLE_RADII_M[name]:
        lowest = lowest_F_A_N(crane, runs, float(rated.envelope_kN[r]), r)
        assert min(lowest) > 0, (r, dict(zip(runs, lowest)))
        gov = env.governing_curve[r]
        order = sorted(runs, key=lambda k: curve_name(pd.Series(dict(
            curve="dynamic", motion=k[0], motion_time_s=k[1], direction=k[2])),
            definition_labels(crane.cfg)) != gov)
        over = 1.01 * float(env.tipping_load_kN[r])
        assert lowest_F_A_N(crane, order[:1], over, r)[0] <= 0, (r, gov)


def test_the_issue_example_holds_now(tmp_path):
    """The defect of issue 16: luffing down at the 10 s speed and stopping at 10 m with the
    published rated load. Before: 59.3 kN tipped the crane (min F_A = -8.4 kN); the published
    value now keeps it standing, by the product's own command."""
    rated = pd.read_csv(REPO / "charts/coles930/rated_chart.csv", comment="#").set_index("radius_m")
    w = float(rated.envelope_kN[10.0])
    res = CliRunner().invoke(app, ["simulate", str(REPO / SHIPPED["coles930"]), "--motion",
                                   "to_radius", "--radius", "10", "--time", "10", "--load", f"{w:g}",
                                   "--no-plots", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "stable: F_A > 0 throughout the motion" in res.output
    old = load_crane(REPO / SHIPPED["coles930"]).simulate(10.0, 59.3, motion="to_radius", radius_m=10.0)
    assert old.min_F_A_kN < 0 and w < 59.3
    assert f"is stable at the published {w:g} kN" in (REPO / "docs/operator_motions.md").read_text()


def test_labels_name_what_is_covered_and_what_is_left_out(tmp_path):
    """A config that leaves definitions out: the chart computes only the covered ones, every
    label says what is covered and what is not, and the re-simulation above skips exactly the
    left-out definitions (rigid boom: cheap)."""
    data = yaml.safe_load((REPO / SHIPPED["coles930"]).read_text())
    data["chart"]["covered_motions"] = ["to_radius", "full"]
    path = tmp_path / "limited.yaml"
    path.write_text(yaml.safe_dump(data))
    res = CliRunner().invoke(app, ["sweep", str(path), "--rigid", "--radii", "9,13", "--times", "10",
                                   "--jobs", "1", "--quiet", "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    chart, rated, manifest = published(tmp_path / "o" / "limited")
    covers = "static; luffing up/down in 10 s: full range, stop at R"
    left = "start at R (from_radius), LMI stop 0.3 s (lmi_stop)"
    assert sorted(set(chart[chart.curve == "dynamic"].motion)) == ["full", "to_radius"]
    assert manifest["settings"]["motion_definitions"] == ["full", "to_radius"]
    assert manifest["settings"]["envelope_covers"] == covers
    assert manifest["settings"]["not_covered"] == left
    assert set(chart.rating_basis) == {f"rated load = tipping load / 1.5, at most 98.1 kN "
                                       f"(structural limit); envelope = lowest of {covers}"}
    header = (tmp_path / "o" / "limited" / "rated_chart.csv").read_text()
    assert f"# envelope = lowest of: {covers}\n" in header
    assert f"# not covered (chart.covered_motions leaves out): {left}\n" in header
    report = build_report(tmp_path / "o" / "limited", run_checks=False)
    assert covers in report and left in report
    cfg = load_config(path)
    check_envelope(chart, definition_labels(cfg))  # the fresh chart, made by this code
    check_rated_columns(chart, rated, ["full", "to_radius"])
    assert {m for m, _, _ in covered_runs(manifest, cfg)} == {"full", "to_radius"}
    assert len(covered_runs(manifest, cfg)) == 3  # full up, full down, stop at R


def test_one_rated_load_everywhere(cfg):
    """Safe luffing and the LMI table quote the published rated chart's load (rigid, two radii)."""
    from flexcrane_cli.charts.plan import BuiltCrane
    from flexcrane_cli.run.extras import RATED_CASE, lmi_outputs, published_rated_kN, safe_luffing_loads

    crane = load_crane(None, rigid=True)
    chart = crane.chart(times_s=[10.0], radii_m=[8.0, 12.0])
    table = chart.rated
    radii, rated = published_rated_kN(crane.cfg, chart.table)
    assert rated == list(table.envelope_kN) and radii == list(table.radius_m)
    _, loads, cases = safe_luffing_loads(crane.cfg, chart.table, [30.0])
    assert [w[0] for w in loads] == rated and {c[0] for c in cases} == {RATED_CASE}
    built = BuiltCrane(chart.crane.cfg, crane.model, True)
    lmi = lmi_outputs(built, chart.table)
    rest = lmi[lmi.case == "rest, rated load"]
    assert list(rest.load_kN) == rated
    dyn = lmi[lmi.motion != "rest"]
    assert set(dyn.motion) == set(MOTION_KINDS) and set(dyn.load_kN) == set(rated)


def test_a_luffing_column_never_rates_above_static():
    """A full-range down point above static (the load lagging behind as the boom passes R) is
    no capacity: the column shows the static value, says so, and the figure marks it."""
    from flexcrane_cli.charts.chart import CAPPED_NOTE, STEP_RULE, rated_chart
    from flexcrane_cli.io.figures import rated_chart_figure

    def rows(curve, rated, motion="", direction="", T=np.nan, validity="ok"):
        return pd.DataFrame(dict(curve=curve, motion=motion, direction=direction, motion_time_s=T,
                                 radius_m=[6.0, 10.0], rated_load_kN=rated,
                                 tipping_load_kN=np.asarray(rated) * 1.5, validity=validity,
                                 governing_curve="static"))

    chart = pd.concat([rows("static", [60.0, 30.0]),
                       rows("dynamic", [80.0, 25.0], "full", "down", 10.0, "large_swing"),
                       rows("envelope", [60.0, 25.0])], ignore_index=True)
    table = rated_chart(chart, 9.81)
    assert table.down_10s_kN.tolist() == [60.0, 25.0]
    assert table.capped_at_static.tolist() == ["down_10s", ""]
    assert table.validity_flags.tolist()[0] == ""  # the shown value is the static one
    fig = rated_chart_figure(table, dict(crane_name="X", rating_note="r", step_rule=STEP_RULE,
                                         flag_notes={}, capped_note=CAPPED_NOTE))
    cells = fig.axes[0].tables[0].get_celld()
    assert cells[(1, 1)].get_text().get_text() == "6.11 t †\n60.0 kN"
    notes = next(t.get_text() for t in fig.texts if t.get_gid() == "rated_notes")
    assert "capped at static" in notes


def test_numbers_of_the_coverage_section():
    """docs/operator_motions.md, "What the default chart covers", from the shipped chart."""
    from flexcrane_cli.charts.chart import rated_chart

    chart, _, _ = published(REPO / "charts" / "coles930")
    text = (REPO / "docs" / "operator_motions.md").read_text()
    full_down = chart.query("motion == 'full' and direction == 'down' and motion_time_s == 10 "
                            "and radius_m == 6").tipping_load_kN.iloc[0]
    static = chart.query("curve == 'static' and radius_m == 6").tipping_load_kN.iloc[0]
    assert f"{full_down:.0f} kN at 6 m against {static:.0f} kN static" in text
    paper_only = chart[chart.curve.isin(["static", "envelope"]) | (chart.motion == "full")]
    capped = rated_chart(paper_only, 9.81, 98.1).set_index("radius_m").capped_at_static
    assert list(capped[capped.str.contains("down_10s")].index) == [8, 9, 10, 11]
    assert "capped at 8–11 m" in text
    env = chart[chart.curve == "envelope"].set_index("radius_m")
    assert set(env.governing_curve.loc[5:]) == {"dynamic 10 s down, LMI stop 0.3 s"}
    assert env.governing_curve.loc[4] == "dynamic 30 s down, LMI stop 0.3 s"
    assert (env.validity.loc[7:] == "large_swing").all() and "large_swing" not in set(env.validity.loc[:6])
    assert "governs at 5–17 m (at 4 m the LMI stop at 30 s), and from 7 m on" in text


def test_simulation_counts_of_the_cost_section():
    """docs/operator_motions.md, "Cost of the default chart": the counts are the manifest's."""
    man = json.loads((REPO / "charts/coles930/manifest.json").read_text())
    text = (REPO / "docs" / "operator_motions.md").read_text()
    full = sum(t["n_simulations"] for t in man["tasks"] if t["label"].split()[-1] in ("up", "down"))
    assert f"| {full} |" in text and f"| {man['n_simulations']} |" in text
    for kind in ("from_radius", "to_radius", "lmi_stop"):
        n = sorted(t["n_simulations"] for t in man["tasks"] if t["label"].endswith(kind))
        assert f"({n[0]}–{n[-1]})" in text


def test_preflight_checks_the_operator_runs_with_their_dwell(model):
    """An output grid that fits the full-range run but not a stop at R with its dwell: refused
    before any simulation, naming the motion time and the run (and not for --motion full)."""
    from flexcrane_cli.charts.preflight import preflight_problems

    data = yaml.safe_load((REPO / SHIPPED["coles930"]).read_text())
    data["solver"]["output_step_s"] = 30 / 199000
    cfg = parse_config(data)
    (line,) = preflight_problems(cfg, model)
    assert line.startswith("motion.times_s[0] (lmi_stop at R = 17 m, its run with the dwell): ")
    assert "at most 200000 per run" in line
    assert preflight_problems(cfg, model, "full") == []
