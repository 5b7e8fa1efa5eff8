"""Issue 17 (part B): nothing unchecked. Bounded numerical settings and the safe end of the
bracket (item 1), cranes and booms that stand (4, 13), confined and neutral inputs (8),
resource bounds (9), a Dask handshake that ends (10), one reader for every command (12).

Every CLI case asserts the exit code and one 'error:' line naming the key or option; rigid
booms and one radius keep them fast (docs/numerics.md, docs/standing.md, docs/limits.md).
"""
from __future__ import annotations

import copy
import math
import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.cli import app
from tests.cli_errors import assert_one_line, error_lines

runner = CliRunner()
REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "configs" / "coles930.yaml"
FAMILY = REPO / "configs" / "coles930_family.yaml"
BASE = yaml.safe_load(CONFIG.read_text())
FAST = ["--times", "10", "--directions", "up", "--radii", "12", "--rigid", "--jobs", "1", "--quiet"]


def cli(*args):
    return runner.invoke(app, [str(a) for a in args])


def crane_file(tmp_path: Path, name: str, change=None, data=None) -> Path:
    d = copy.deepcopy(BASE if data is None else data)
    if change is not None:
        change(d)
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def run_cli_process(args, timeout_s: float, env_extra=None):
    """``crane-chart ARGS`` in its own process (so that a hang on the old code fails the test
    by the timeout instead of hanging the suite)."""
    env = dict(os.environ, PYTHONPATH=str(REPO), **(env_extra or {}))
    return subprocess.run([sys.executable, "-m", "flexcrane_cli.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout_s, env=env)


# ---------------------------------------------------------------------------------------------
# 1. numerical settings: bounded, the safe end published, a chart that checks itself
# ---------------------------------------------------------------------------------------------
def test_1_solver_tolerances_beyond_the_verified_range_are_refused(tmp_path):
    """solver.rtol 0.2 / atol 1e-2 published capacities 13-16 % high, flagged ok."""
    path = crane_file(tmp_path, "loose", lambda d: d["solver"].update(rtol=0.2, atol=1e-2))
    res = cli("validate", path)
    assert res.exit_code == 2, res.output
    lines = error_lines(res)
    assert len(lines) == 2 and "solver.rtol: 0.2: outside the verified range" in lines[0]
    assert "solver.atol: 0.01: outside the verified range" in lines[1]
    res = cli("sweep", path, *FAST, "--out", tmp_path / "o")
    assert res.exit_code == 2 and not (tmp_path / "o" / "loose").exists(), res.output


@pytest.mark.parametrize("key, value", [("output_step_s", 0.5), ("max_drift_m", 1.0)])
def test_1_other_solver_settings_are_bounded(tmp_path, key, value):
    path = crane_file(tmp_path, key, lambda d: d["solver"].update({key: value}))
    assert_one_line(cli("validate", path), 2, f"solver.{key}", "verified range")


def test_1_chart_tolerance_out_of_scale_names_the_option(tmp_path):
    """--tolerance-kN 50 published the midpoint of a 50 kN bracket (63.0 vs 61.4 kN)."""
    res = cli("sweep", CONFIG, *FAST, "--tolerance-kN", "50", "--out", tmp_path / "o")
    line = assert_one_line(res, 2, "--tolerance-kN", "chart.tolerance_kN: 50", "smallest static tipping load")
    assert not (tmp_path / "o" / "coles930").exists(), line
    path = crane_file(tmp_path, "tol", lambda d: d["chart"].update(tolerance_kN=50.0))
    assert_one_line(cli("validate", path), 2, "chart.tolerance_kN: 50")


def test_1_published_load_is_the_safe_end_of_the_bracket():
    """The chart load is the largest load known not to tip (g(lo) > 0), never the midpoint:
    a synthetic deciding reaction g(W) = 1000 (61.4 − W) N with a wide tolerance."""
    from flexcrane_cli.charts.tipping import ChartPoint, bracket_search

    root = 61.4
    g = lambda loads: np.array([[1000.0 * (root - w)] for w in loads])  # noqa: E731

    lo, hi, *_ = bracket_search(g, [50.0], 5.0)[0]
    point = ChartPoint(12.0, 0.5, lo, hi)
    assert lo < root <= hi and hi - lo <= 5.0
    assert point.tipping_load_kN == lo and g([point.tipping_load_kN])[0, 0] > 0
    assert ChartPoint(1.0, 0.1, 3.0, math.inf).tipping_load_kN == math.inf


def test_1_root_shift_of_the_self_check():
    from flexcrane_cli.charts.numerics import root_shift_kN

    assert root_shift_kN(10.0, 10.1, 50.0, -50.0) == pytest.approx(0.05)  # still bracketed
    assert root_shift_kN(10.0, 10.1, -20.0, -120.0) == pytest.approx(-0.02)  # lo tips now
    assert root_shift_kN(10.0, 10.1, 120.0, 20.0) == pytest.approx(0.12)  # hi holds now
    assert root_shift_kN(10.0, 10.1, 5.0, 10.0) == math.inf  # g rises: noise


def test_1_chart_checks_itself_and_names_the_settings(tmp_path):
    """Within the bounds (rtol 1e-3, atol 1e-4) but a chart tolerance finer than they
    resolve: the tolerance-halved re-run moves the tipping load by more than the tolerance."""
    path = crane_file(tmp_path, "fine", lambda d: (d["solver"].update(rtol=1e-3, atol=1e-4),
                                                   d["chart"].update(tolerance_kN=0.001)))
    before = set(tmp_path.iterdir())
    res = cli("sweep", path, "--times", "10", "--directions", "down", "--radii", "17", "--rigid",
              "--jobs", "1", "--quiet", "--out", tmp_path / "o")
    assert res.exit_code == 1, res.output
    line = next(l for l in error_lines(res) if "solver.rtol" in l)
    assert "solver.rtol = 0.001, solver.atol = 0.0001" in line and "chart.tolerance_kN = 0.001" in line
    assert "R = 17 m" in line and "Traceback" not in res.output
    assert not (tmp_path / "o" / "fine").exists() and set(tmp_path.iterdir()) - before <= {tmp_path / "o"}


def test_1_default_chart_records_its_self_check(tmp_path):
    """The shipped chart's manifest counts the self-check's simulations; every checked point
    moved by less than the tolerance (0.1 kN)."""
    import json

    m = json.loads((REPO / "charts" / "coles930" / "manifest.json").read_text())
    sc = m["self_check"]
    assert sc["n_simulations"] == len(m["tasks"]) * 6  # every curve: 3 points x the bracket's 2 loads
    assert 0 < sc["largest_shift_kN"] <= m["settings"]["tolerance_kN"]


# ---------------------------------------------------------------------------------------------
# 4. a boom that stands, a hook above the ground
# ---------------------------------------------------------------------------------------------
def test_4_boom_that_cannot_carry_its_own_weight_is_refused_everywhere(tmp_path):
    import flexcrane_cli as fc

    path = crane_file(tmp_path, "soft", lambda d: d["boom"].update(youngs_modulus_Pa=1e8))
    for args in (("validate", path), ("sweep", path, *FAST, "--out", tmp_path / "o"),
                 ("modes", path, "--out", tmp_path / "m"),
                 ("simulate", path, "--rigid", "--no-plots", "--out", tmp_path / "s")):
        assert_one_line(cli(*args), 2, "boom.youngs_modulus_Pa", "buckles under its own weight")
    with pytest.raises(fc.ConfigError, match="buckles under its own weight"):
        fc.load_crane(path)
    assert not any((tmp_path / d).exists() for d in ("m", "s")) and not any((tmp_path / "o").iterdir())


def test_4_numpy_buckling_factor_equals_the_scipy_one():
    """Bookkeeping: the checks' λ_cr (numpy, Cholesky + eigvalsh: validate loads no scipy) and
    modal.buckling_load_factor (scipy's generalised eigh, itself tested against Greenhill's
    standing column q L³ = 7.837 EI in test_second_order) on the same matrices."""
    from flexcrane_cli.dynamics.modal import buckling_load_factors, buckling_load_factor
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.model.crane import build_model

    model = build_model(load_config(CONFIG))
    for th, m in ((math.radians(75), 0.0), (math.radians(40), 5000.0), (0.3, 20000.0)):
        assert buckling_load_factors(model, th, m)[0] == pytest.approx(
            buckling_load_factor(model, th, m), rel=1e-9)
    assert buckling_load_factors(model, 0.0, 100.0)[0] == math.inf


def test_4_modes_and_simulate_refuse_a_load_past_buckling(tmp_path):
    """coles930 buckles at rest at 75 deg under about 2569 kN: --load 3000 has no frequencies."""
    assert_one_line(cli("modes", CONFIG, "--load", "3000", "--out", tmp_path / "m"), 2, "--load: 3000",
              "buckles under this hook load", "at most 25")
    assert_one_line(cli("simulate", CONFIG, "--load", "3000", "--no-plots", "--out", tmp_path / "s"), 2,
              "--load: 3000", "buckles")
    assert not (tmp_path / "m").exists() and not (tmp_path / "s").exists()


def test_4_buckling_load_is_where_the_factor_is_one():
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.dynamics.modal import buckling_load_factors, buckling_load_kN
    from flexcrane_cli.model.crane import build_model

    model = build_model(load_config(CONFIG))
    th = math.radians(75)
    w = buckling_load_kN(model, th)
    lam = buckling_load_factors(model, th, np.array([0.999, 1.001]) * w * 1e3 / model.gravity)
    assert lam[0] > 1 > lam[1]


def test_4_chart_radius_where_the_boom_buckles_before_the_crane_tips(tmp_path):
    path = crane_file(tmp_path, "semisoft", lambda d: d["boom"].update(youngs_modulus_Pa=3e9))
    assert_one_line(cli("validate", path), 2, "chart.radii_m[0]: 4", "buckles at rest before the crane tips")


def test_4_static_column_flags_a_boom_beyond_its_validity(tmp_path):
    """λ_cr > 1 under the static tipping load, but 1/λ_cr above validity.max_buckling_ratio:
    the static row is flagged 'buckling', not 'ok' (no simulation: the static curve only)."""
    from flexcrane_cli.charts.chart import assemble_chart
    from flexcrane_cli.charts.plan import BuiltCrane
    from flexcrane_cli.config.reading import load_config

    cfg = load_config(crane_file(tmp_path, "flex", lambda d: (
        d["boom"].update(youngs_modulus_Pa=5e10), d["chart"].update(radii_m=[6.0, 16.0]))))
    chart = assemble_chart(BuiltCrane.build(cfg), [])
    static = chart[chart.curve == "static"].set_index("radius_m").validity
    assert static[6.0] == "buckling" and static[16.0] == "ok"


def test_4_sagged_static_load_below_the_buckling_load(tmp_path):
    """The sagged static tipping load's bracket stops below the buckling load: with a softer
    boom, 4 x the rigid load is past buckling (the old bracket end gave NaN there)."""
    from flexcrane_cli.charts.tipping import (jack_reaction_at_rest_N, static_tipping_load_N,
                                              static_tipping_load_sagged_N)
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.dynamics.modal import buckling_load_kN
    from flexcrane_cli.model.crane import build_model

    cfg = load_config(crane_file(tmp_path, "flex", lambda d: d["boom"].update(youngs_modulus_Pa=2e10)))
    model = build_model(cfg)
    th = float(model.geometry.theta_at_radius(10.0))
    rigid_kN = static_tipping_load_N(model, th)[0] / 1e3
    assert 4 * rigid_kN > buckling_load_kN(model, th) > rigid_kN  # the case of the issue
    w = static_tipping_load_sagged_N(model, th)[0] / 1e3
    assert np.isfinite(w) and w < rigid_kN
    assert abs(jack_reaction_at_rest_N(model, th, [w])[0]) < 1e-3 * w * 1e3


def test_4_a_chart_load_the_boom_cannot_hold_is_no_chart_point():
    """A dynamic tipping load above the boom's buckling load at its radius (coles930 at 6 m:
    about 2710 kN) is never published: SimulationError naming the point."""
    from flexcrane_cli.charts.numerics import check_loads_stand
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.dynamics.simulate import SimulationError
    from flexcrane_cli.model.crane import build_model

    model = build_model(load_config(CONFIG))
    check_loads_stand(model, [6.0, 12.0], [533.0, 65.0], ["a", "b"])
    with pytest.raises(SimulationError, match="the tipping load b is 3000 kN, but the boom buckles"):
        check_loads_stand(model, [12.0, 6.0], [65.0, 3000.0], ["a", "b"])


def test_4_hook_load_below_the_ground_is_refused(tmp_path):
    path = crane_file(tmp_path, "rope", lambda d: d["rope"].update(initial_length_m=5.0))
    assert_one_line(cli("validate", path), 2, "rope.initial_length_m: 5", "below the ground",
              "shorter than 2.575 m")
    assert_one_line(cli("simulate", path, "--rigid", "--no-plots", "--out", tmp_path / "s"), 2,
              "rope.initial_length_m")


# ---------------------------------------------------------------------------------------------
# 13. tipping backwards over the rear jack (eq. 21 mirrored)
# ---------------------------------------------------------------------------------------------
def _total_weight_N(model, load_kN=0.0):
    """F_C plus every moving mass' weight plus the hook load: the vertical balance."""
    rods = model.bracket.mass_kg + model.piston.mass_kg + model.cylinder.mass_kg
    return model.chassis_weight_N + model.gravity * (model.boom.mass_kg + rods) + 1e3 * load_kN


def test_13_front_jack_reaction_at_rest_closes_the_vertical_balance():
    """F_B (moment balance about the rear jack) + F_A (about the front jack, eq. 21's
    d'Alembert form) = the whole weight, rigid crane at rest, with and without a load (the oil
    column's weight varies with the stroke and is added from its own formula)."""
    from flexcrane_cli.charts.standing import front_jack_reaction_at_rest_N
    from flexcrane_cli.charts.tipping import jack_reaction_at_rest_N
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.model.crane import build_model

    model = build_model(load_config(CONFIG), rigid=True)
    geo = model.geometry
    for deg in (0.0, 35.0, 75.0):
        th = math.radians(deg)
        D = geo.eye_position(np.array([th]))[0]
        head = math.hypot(*(D - np.asarray(geo.B0))) - geo.piston_length
        oil_N = model.gravity * model.oil_density * model.oil_area_m2 * head
        for w in (0.0, 40.0):
            fa = jack_reaction_at_rest_N(model, th, [max(w, 1e-9)])[0]
            fb = front_jack_reaction_at_rest_N(model, th, w)[0]
            assert fa + fb == pytest.approx(_total_weight_N(model, w) + oil_N, rel=1e-9)


def test_13_dynamic_front_jack_reaction_two_ways():
    """F_B over a fast unloaded motion: eq. 21 mirrored from the joint forces (history) and the
    d'Alembert moments about the rear jack (the chart's check) agree; with F_A they close the
    chassis' vertical balance F_A + F_B = F_C − F_A0y − F_B0y at every step."""
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.dynamics.simulate import settings_from_config, simulate, simulate_batch
    from flexcrane_cli.model.crane import build_model

    cfg = load_config(CONFIG)
    model = build_model(cfg)
    st = settings_from_config(cfg, motion_time_s=5.0, direction="up", ramp_s=0.5, load_kN=1e-3)
    r = simulate(model, st)
    geo = model.geometry
    _, _, M = simulate_batch(model, st, [1e-3], chassis_moments_about=[geo.jack_rear])
    fb = (model.chassis_weight_N * (geo.chassis_cg_x - geo.jack_rear[0]) - M[0, 0]) / geo.arm_jacks_m
    np.testing.assert_allclose(r.F_B_N, fb, atol=1e-6 * model.chassis_weight_N)
    np.testing.assert_allclose(r.F_A_N + r.F_B_N,
                               model.chassis_weight_N - r.F_A0_N[:, 1] - r.F_B0_N[:, 1],
                               atol=1e-6 * model.chassis_weight_N)
    assert r.F_B_N.min() < 0.5 * r.F_B_N[0]  # the stop at the top lifts the front jack's load


def test_13_crane_that_tips_backwards_in_a_motion_is_not_charted(tmp_path):
    """Chassis centre 0.4 m ahead of the rear jack, 5 s up: the stop at 75 deg throws the
    unloaded crane backwards (F_B < 0): exit 1 naming the motion, nothing written."""
    path = crane_file(tmp_path, "light", lambda d: (d["points"].update(chassis_cg_x_m=-0.5),
                                                    d.pop("footprint"), d.pop("pads", None)))
    assert cli("validate", path).exit_code == 0  # it stands at rest
    res = cli("sweep", path, "--times", "5", "--directions", "up", "--radii", "12", "--rigid",
              "--jobs", "1", "--quiet", "--out", tmp_path / "o")
    assert res.exit_code == 1, res.output
    line = next(l for l in error_lines(res) if "backwards" in l)
    assert "motion.times_s[0] = 5 s (up)" in line and "rear jack" in line
    assert not (tmp_path / "o" / "light").exists()


def test_13_safe_luffing_time_counts_tipping_backwards():
    """The light crane with 0.4 s valve ramps, 5 kN at 12 m: F_A stays far above the margin
    (169 kN) but the stop at the top of a 5 s motion lifts the front jack (F_B = −33 kN): that
    time is unsafe; at 10 s it is safe (F_B = +2.7 kN decides)."""
    from flexcrane_cli.charts.safe_luffing import deciding_reactions_N
    from flexcrane_cli.config.reading import parse_config
    from flexcrane_cli.model.crane import build_model

    d = copy.deepcopy(BASE)
    d["points"]["chassis_cg_x_m"] = -0.5
    d.pop("footprint")
    d.pop("pads", None)  # the pads need the jacks in plan
    d["safe_luffing"] = {"ramp_s": 0.4}
    cfg = parse_config(d)
    model = build_model(cfg, rigid=True)
    assert deciding_reactions_N(model, cfg, 5.0, "up", "full", [(12.0, 5.0)])[0] < -30e3
    assert 0 < deciding_reactions_N(model, cfg, 10.0, "up", "full", [(12.0, 5.0)])[0] < 5e3


def test_13_unloaded_crane_at_rest_tipping_backwards(tmp_path):
    """At rest: the config's checks keep the chassis' centre between the jacks; a moving mass
    behind the rear jack (here: the chassis moved behind it in the model) is the preflight's."""
    from dataclasses import replace

    from flexcrane_cli.charts.standing import rear_stability_problems
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.model.crane import build_model

    cfg = load_config(CONFIG)
    model = build_model(cfg, rigid=True)
    assert rear_stability_problems(cfg, model) == []
    behind = replace(model, geometry=replace(model.geometry, chassis_cg_x=-3.0))
    (line,) = rear_stability_problems(cfg, behind)
    assert line.startswith("points.chassis_cg_x_m: 1.23: the unloaded crane tips backwards")


# ---------------------------------------------------------------------------------------------
# 8. confined family base, names that cannot start a formula, '$' in names
# ---------------------------------------------------------------------------------------------
def _family(tmp_path, **changes) -> Path:
    data = yaml.safe_load(FAMILY.read_text())
    data.update(changes)
    p = tmp_path / "fam.yaml"
    p.write_text(yaml.safe_dump(data))
    (tmp_path / "coles930.yaml").write_text(CONFIG.read_text())
    return p


@pytest.mark.parametrize("base, needle", [("/etc/passwd", "relative to the family file"),
                                          ("../coles930.yaml", "without '..'"),
                                          ("link.yaml", "outside the family file's folder"),
                                          ("notes.yaml", "not a crane description")])
def test_8_family_base_is_confined_and_never_echoed(tmp_path, base, needle):
    sub = tmp_path / "f"
    sub.mkdir()
    (sub / "link.yaml").symlink_to(CONFIG)
    (sub / "notes.yaml").write_text("secret: hunter2\nroot: x:0:0\n")
    p = _family(sub, base=base)
    for args in (("validate", p), ("sweep", p, *FAST, "--out", tmp_path / "o")):
        res = cli(*args)
        assert_one_line(res, 2, "base:", needle)
        assert not any(s in res.output for s in ("hunter2", "x:0:0", "/bin/", "nologin", "daemon"))


@pytest.mark.parametrize("where, change, needle", [
    ("crane", lambda d: d.update(name="=HYPERLINK(\"http://x\")"), "name:"),
    ("crane", lambda d: d.update(name="COLES, @cmd"), "name:"),
    ("family", dict(options={"outriggers": {"=cmd": {"points.jack_front_m": [4.6, -1.77]}}}), "options.outriggers"),
    ("family", dict(variations={"boom.stations[0].name": ["-2+3"]}), "variations.boom.stations[0].name"),
])
def test_8_names_reaching_csv_cells_cannot_start_a_formula(tmp_path, where, change, needle):
    p = crane_file(tmp_path, "named", change) if where == "crane" else _family(tmp_path, **change)
    line = assert_one_line(cli("validate", p), 2, needle)
    assert "formula" in line or "name must be a name" in line


def test_8_sector_names_of_negative_angles_are_no_formula():
    from flexcrane_cli.charts.slewing import parse_slew, footprint_from_config
    from flexcrane_cli.config.reading import load_config

    fp = footprint_from_config(load_config(CONFIG))
    names = [s.name for s in parse_slew("-30,-40:10,30,front", fp)]
    assert names == ["psi-30deg", "psi-40-10deg", "30deg", "front"]


def test_8_dollar_in_a_crane_name_is_text_in_every_figure(tmp_path):
    """'$\\notacommand$' in the crane and a station name: every figure of sweep (chart, rated
    chart, sectors, LMI, safe luffing) and simulate is written, the name shown literally."""
    import matplotlib.cbook as cbook
    import matplotlib.text

    from flexcrane_cli.charts.chart import assemble_chart
    from flexcrane_cli.charts.plan import BuiltCrane
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.io.chart_files import load_chart_plot, rated_chart_files
    from flexcrane_cli.io.range_diagram import range_diagram_figure

    def named(d):
        d["name"] = r"crane $\notacommand$ x"
        d["boom"]["stations"][1]["name"] = r"G$\alpha"
        d["plots"]["stations"] = [r"G$\alpha", "tip"]

    path = crane_file(tmp_path, "dollar", named)
    res = cli("sweep", path, *FAST, "--slew", "front", "--lmi", "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    res = cli("simulate", path, "--rigid", "--out", tmp_path / "s")
    assert res.exit_code == 0, res.output
    pngs = sorted(p.name for p in (tmp_path / "o" / "dollar").glob("*.png")) + sorted(
        p.name for p in (tmp_path / "s").glob("*.png"))
    assert len(pngs) == 5 + 4, pngs  # + range_diagram.png (docs/lift_planning.md §5)
    cfg = load_config(path)
    chart = assemble_chart(BuiltCrane.build(cfg, True), [])
    for fig in (load_chart_plot(cfg, chart), rated_chart_files(cfg, chart)[1],
                range_diagram_figure(cfg, chart)):
        texts = [t.get_text() for t in fig.findobj(matplotlib.text.Text)]
        shown = [t for t in texts if "notacommand" in t]
        assert shown and not any(cbook.is_math_text(t) for t in shown)


# ---------------------------------------------------------------------------------------------
# 9. resource bounds, counted before any work
# ---------------------------------------------------------------------------------------------
def test_9_family_of_a_million_members_refused_at_once(tmp_path):
    p = _family(tmp_path, variations={"chassis.counterweight_N": [float(i) for i in range(1000)],
                                      "chassis.counterweight_x_m": [-0.5 - 1e-4 * i for i in range(1000)]},
                options={})
    t0 = time.perf_counter()
    res = run_cli_process(["validate", p], timeout_s=60)
    assert res.returncode == 2, res.stderr
    assert "variations: 1000000 members" in res.stderr and "at most 100" in res.stderr
    assert time.perf_counter() - t0 < 30


def test_9_ten_thousand_radii_are_refused_quickly(tmp_path):
    """(The old O(n²) duplicate check took minutes on a 1 MiB list; the count is refused
    first, and the duplicate check is O(n log n): test_9_duplicate_check_is_exact_and_n_log_n.)"""
    d = copy.deepcopy(BASE)
    d["chart"]["radii_m"] = [round(4.0 + 13.0 * i / 10000, 4) for i in range(10000)]
    path = tmp_path / "radii.yaml"
    path.write_text(yaml.safe_dump(d, default_flow_style=None, width=1 << 30))
    assert path.stat().st_size < 1 << 20
    res = run_cli_process(["validate", path], timeout_s=60)
    assert res.returncode == 2 and "chart.radii_m: 10000 items: at most 500" in res.stderr, res.stderr


def test_9_duplicate_check_is_exact_and_n_log_n():
    from flexcrane_cli.config.checks import first_duplicate

    rng = np.random.default_rng(3)
    for _ in range(200):
        v = list(rng.integers(0, 30, size=int(rng.integers(1, 12))).astype(float))
        brute = next(((i, j) for i in range(len(v)) for j in range(i) if v[j] == v[i]), None)
        got = first_duplicate(v)
        assert (got is None) == (brute is None) and (got is None or got[0] == brute[0])
    t0 = time.perf_counter()
    assert first_duplicate([float(i) for i in range(200_000)]) is None
    assert time.perf_counter() - t0 < 2.0
    assert first_duplicate([1.0, 2.0, 1.0 + 1e-12]) == (2, 0)
    assert first_duplicate(["up", "down", "up"]) == (2, 0)


def test_9_thousands_of_slew_angles_are_refused(tmp_path):
    res = run_cli_process(["sweep", CONFIG, *FAST, "--slew", ",".join(map(str, range(3000))),
                           "--out", tmp_path / "o"], timeout_s=120)
    assert res.returncode == 2, res.stderr
    lines = [l for l in res.stderr.splitlines() if l.startswith("error:")]
    assert len(lines) == 1 and "--slew" in lines[0] and "at most 16" in lines[0], res.stderr
    assert not (tmp_path / "o" / "coles930").exists()


@pytest.mark.parametrize("loads, needle", [("1e308", "--loads: 1e+308: outside the plausible"),
                                           ("40,60,40", "given twice")])
def test_9_extra_loads_are_bounded(tmp_path, loads, needle):
    for args in (("sweep", CONFIG, *FAST, "--safe-luffing", "--loads", loads, "--out", tmp_path / "o"),
                 ("luffing-time", CONFIG, "--radii", "12", "--rigid", "--loads", loads,
                  "--out", tmp_path / "l")):
        assert_one_line(cli(*args), 2, needle)
    assert not (tmp_path / "o" / "coles930").exists() and not (tmp_path / "l").exists()


@pytest.mark.parametrize("table, needle", [({5.0: 1e12}, "chart.manufacturer_kN[5]: 1e+12"),
                                           ({1e9: 50.0}, "chart.manufacturer_kN[1000000000]")])
def test_9_manufacturer_chart_is_bounded(tmp_path, table, needle):
    path = crane_file(tmp_path, "maker", lambda d: d["chart"].update(manufacturer_kN=table))
    assert_one_line(cli("validate", path), 2, needle, "plausible")


# ---------------------------------------------------------------------------------------------
# 10. a scheduler address that accepts but never speaks Dask
# ---------------------------------------------------------------------------------------------
def test_10_silent_scheduler_ends_with_one_line(monkeypatch, tmp_path):
    pytest.importorskip("distributed")
    import flexcrane_cli.run.executor_dask as executor_dask

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    held = []
    threading.Thread(target=lambda: held.extend(srv.accept() for _ in range(4)), daemon=True).start()
    monkeypatch.setattr(executor_dask, "HANDSHAKE_TIMEOUT_S", 1.0, raising=False)
    box = {}
    runner_thread = threading.Thread(target=lambda: box.update(res=cli(
        "sweep", CONFIG, *FAST, "--scheduler", f"tcp://127.0.0.1:{srv.getsockname()[1]}",
        "--out", tmp_path / "o")), daemon=True)
    runner_thread.start()
    runner_thread.join(60)
    srv.close()
    assert not runner_thread.is_alive(), "the sweep hangs on a silent scheduler"
    assert_one_line(box["res"], 1, "--scheduler tcp://127.0.0.1", "no Dask scheduler answered within 1 s")
    assert not (tmp_path / "o" / "coles930").exists()


# ---------------------------------------------------------------------------------------------
# 12. one reader, one verdict
# ---------------------------------------------------------------------------------------------
def test_12_family_file_with_upper_case_suffix_is_one_for_every_command(tmp_path):
    from flexcrane_cli.config.family import load_any, sweep_inputs

    p = _family(tmp_path)
    upper = p.with_suffix(".YAML")
    p.rename(upper)
    names = [n for n, _ in load_any(upper)]
    assert len(names) == 6 and [i.name for i in sweep_inputs([upper])] == names
    assert cli("validate", upper).exit_code == 0


def test_12_item_key_variation_gives_folder_names_validate_and_sweep_agree_on(tmp_path):
    from flexcrane_cli.config.family import load_any
    from flexcrane_cli.config.reading import check_output_name

    station = dict(BASE["boom"]["stations"][1], height_m=0.85)
    p = _family(tmp_path, variations={"boom.stations[1]": [station]}, options={})
    (name, _), = load_any(p)
    assert name.split("/")[1].startswith("stations_1-")
    check_output_name(name.split("/")[1], p)
    assert cli("validate", p).exit_code == 0


def test_12_too_long_option_name_is_refused_before_any_work(tmp_path):
    long = "o" * 63
    p = _family(tmp_path, options={"outriggers": {long: {"points.jack_front_m": [4.6, -1.77]}},
                                   "g" * 60: {"x" * 60: {"boom.damping_ratio": 0.02}},
                                   "h" * 60: {"y" * 60: {"boom.damping_ratio": 0.02}}})
    for args in (("validate", p), ("sweep", p, *FAST, "--out", tmp_path / "o")):
        res = cli(*args)
        assert res.exit_code == 2 and "at most 200" in res.output, res.output
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").rglob("*.csv"))


@pytest.mark.parametrize("change, key", [
    (lambda d: d["rope"].update(initial_length_m=5.0), "rope.initial_length_m"),
    (lambda d: d["boom"].update(youngs_modulus_Pa=1e8), "boom.youngs_modulus_Pa"),
    (lambda d: d["chart"].update(tolerance_kN=50.0), "chart.tolerance_kN"),
    (lambda d: (d["motion"].update(times_s=[3990.0], ramp_s_by_time={}),
                d["solver"].update(output_step_s=0.02)), "motion.times_s[0]"),
])
def test_12_every_command_gives_the_same_verdict(tmp_path, change, key):
    """validate, sweep, simulate, modes, luffing-time and load_crane refuse a description for
    the same reason, before any work (the output grid's was missed by load_crane, the others
    by all)."""
    import flexcrane_cli as fc

    path = crane_file(tmp_path, "bad", change)
    lines = set()
    for args in (("validate", path), ("sweep", path, "--jobs", "1", "--quiet", "--out", tmp_path / "o"),
                 ("simulate", path, "--no-plots", "--out", tmp_path / "s"),
                 ("modes", path, "--out", tmp_path / "m"),
                 ("luffing-time", path, "--out", tmp_path / "l")):
        line = assert_one_line(cli(*args), 2, key)
        lines.add(line.split(key, 1)[1])
    with pytest.raises(fc.ConfigError) as exc:
        fc.load_crane(path)
    lines.add(str(exc.value).splitlines()[0].split(key, 1)[1])
    assert len(lines) == 1, lines
    assert not any((tmp_path / d).exists() for d in "sml") and not any((tmp_path / "o").iterdir())


def test_12_family_file_for_a_single_crane_command(tmp_path):
    import flexcrane_cli as fc

    p = _family(tmp_path)
    with pytest.raises(fc.ConfigError, match="chart family of 6 cranes"):
        fc.load_crane(p)
    assert_one_line(cli("simulate", p, "--no-plots", "--out", tmp_path / "s"), 2, "chart family")


# ---------------------------------------------------------------------------------------------
# the documented bounds are the code's
# ---------------------------------------------------------------------------------------------
def test_docs_bounds_tables_are_the_constants():
    """docs/numerics.md's bounds table is NUMERICAL_BOUNDS (and its tolerance fraction),
    docs/limits.md's size table the constants it names."""
    from flexcrane_cli import cli as cli_module
    from flexcrane_cli.charts import numerics, slewing
    from flexcrane_cli.config import family, reading, values

    text = (REPO / "docs" / "numerics.md").read_text()
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if line.startswith("| `") and len(cells) == 3:
            rows[cells[0].strip("`").replace("[i]", "[]")] = (float(cells[1]), float(cells[2]))
    assert rows == {k: (float(lo), float(hi)) for k, (lo, hi) in values.NUMERICAL_BOUNDS.items()}
    lo, hi = numerics.TOLERANCE_FRACTION
    assert f"between {lo:g} and {hi:.0%}" in text
    limits = (REPO / "docs" / "limits.md").read_text()
    for const in (family.MAX_FAMILY_MEMBERS, values.MAX_CHART_RADII, values.MAX_MOTION_TIMES,
                  values.MAX_PLOT_STATIONS, values.MAX_MANUFACTURER_POINTS, slewing.MAX_SECTORS,
                  cli_module.MAX_EXTRA_LOADS, cli_module.MAX_OPTION_ITEMS,
                  reading.MAX_OUTPUT_NAME_BYTES):
        assert f"| {const} " in limits or f"| {const} radii" in limits or f"| {const} times" in \
            limits or f"| {const} sectors" in limits or f"| {const} loads" in limits or \
            f"| {const} items" in limits or f"| {const} bytes" in limits or \
            f"| {const} points" in limits, const
