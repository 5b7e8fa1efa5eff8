"""'Nothing wrong said, nothing lost': one CLI test per guarantee.

Each test asserts the exit code, the one-line message naming the config key or CLI option, and
that an earlier chart set in the output directory is byte-identical afterwards. Rigid booms and
one or two radii keep them fast.
"""
from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.cli import app
from tests.cli_errors import assert_one_line, error_lines

runner = CliRunner()
REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "configs" / "coles930.yaml"
FAST = ["--times", "10", "--directions", "up", "--radii", "12", "--rigid", "--jobs", "1", "--quiet"]


def cli(*args):
    return runner.invoke(app, [str(a) for a in args])


def snapshot(directory: Path) -> dict[str, bytes]:
    """Every file under a directory (relative path -> bytes), hidden ones included."""
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*"))
            if p.is_file()}


def mutated(tmp_path: Path, name: str, change) -> Path:
    data = yaml.safe_load(CONFIG.read_text())
    change(data)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def earlier(tmp_path_factory) -> Path:
    """An --out directory holding the chart set of an earlier (rigid, one-radius) run."""
    out = tmp_path_factory.mktemp("earlier")
    res = cli("sweep", CONFIG, *FAST, "--out", out)
    assert res.exit_code == 0, res.output
    return out


@pytest.fixture
def out(earlier, tmp_path) -> Path:
    """A fresh copy of the earlier output directory for one test."""
    dst = tmp_path / "charts"
    shutil.copytree(earlier, dst)
    return dst


# ---------------------------------------------------------------------------------------------
# 1. a motion the output grid cannot resolve is never "stable"
# ---------------------------------------------------------------------------------------------
def test_1_motion_shorter_than_output_step_is_resolved(tmp_path, out):
    """4 ms for 75 deg: the old grid sampled t = 0 only (dynamic curve 'inf', 'no tipping
    found', envelope = static). Now the grid has 200 steps: such a motion throws the crane
    even unloaded, and no chart is made for it (docs/standing.md; it was a ~0 kN curve)."""
    before = snapshot(out)
    res = cli("sweep", CONFIG, "--times", "0.004", "--directions", "up", "--radii", "12",
              "--jobs", "1", "--quiet", "--out", tmp_path / "fast")
    assert res.exit_code == 1, res.output
    assert "motion.times_s[0] = 0.004 s (up): the unloaded crane tips" in res.output
    assert not (tmp_path / "fast" / "coles930").exists()
    assert snapshot(out) == before


def test_1_simulate_coarse_output_step_not_stable(tmp_path):
    path = mutated(tmp_path, "coarse", lambda d: d["solver"].__setitem__("output_step_s", 0.02))
    res = cli("simulate", path, "--time", "0.004", "--no-plots", "--out", tmp_path / "s")
    assert res.exit_code == 0, res.output
    hist = pd.read_csv(tmp_path / "s" / "history.csv")
    assert len(hist) >= 201  # MIN_STEPS_PER_MOTION + 1
    assert "TIPS" in res.output and "stable" not in res.output


def test_1_output_grid_rule():
    """The grid: finest of output_step_s, T/200, ramp/10, period of the lowest boom mode/10;
    the COLES 930 default (0.01 s) is unchanged, so its charts are."""
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.model.crane import build_model
    from flexcrane_cli.dynamics.simulate import output_times_s, settings_from_config

    cfg = load_config(None)
    model = build_model(cfg)
    for T in (10.0, 30.0):
        t = output_times_s(model, settings_from_config(cfg, motion_time_s=T))
        assert len(t) == round(T / 0.01) + 1
    st = settings_from_config(cfg, motion_time_s=30.0, output_step_s=1e308)
    dt = np.diff(output_times_s(model, st))
    f1 = model.boom.modes.frequency_Hz.min()
    assert dt.max() <= 1 / (10 * f1) + 1e-12
    rigid = model.as_rigid()
    dt_r = np.diff(output_times_s(rigid, settings_from_config(cfg, motion_time_s=0.004)))
    assert dt_r.max() <= 0.004 * 0.05 / 10 + 1e-15  # ramp / 10 (ramp = 5 % of T)


def test_1_grid_convergence_of_the_rigid_chart():
    """Independent check of the default grid: halving the output step moves the rigid 10 s
    chart by far less than the 0.1 kN tolerance; the coarsest allowed grid (1e308 requested)
    stays within 0.5 %."""
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.model.crane import build_model
    from flexcrane_cli.dynamics.simulate import settings_from_config
    from flexcrane_cli.charts.tipping import rigid_tipping_loads_kN

    cfg = load_config(None)
    rigid = build_model(cfg).as_rigid()
    radii = np.array([6.0, 12.0, 17.0])
    w = {dt: rigid_tipping_loads_kN(rigid, settings_from_config(cfg, motion_time_s=10.0,
                                                                output_step_s=dt), radii)
         for dt in (1e308, 0.01, 0.005)}
    assert np.abs(w[0.01] - w[0.005]).max() < 0.02
    np.testing.assert_allclose(w[1e308], w[0.005], rtol=5e-3)


def test_1_grid_convergence_of_the_flexible_jack_reaction(cfg, model):
    """Flexible boom, 10 s up: g_R (the lowest F_A beyond each chart radius) on the coarsest grid
    the rule allows (10 steps per period of the 5.08 Hz mode) is within 300 N of a 4x finer grid
    than the default (measured 135 N, about 0.08 kN of hook load: below the chart tolerance)."""
    from flexcrane_cli.dynamics.simulate import settings_from_config, simulate_batch
    from flexcrane_cli.charts.tipping import min_reaction_beyond

    theta_R = model.geometry.theta_at_radius(np.array([6.0, 12.0, 17.0]))
    g = {}
    for dt in (1e308, 0.0025):
        _, th, FA = simulate_batch(model, settings_from_config(cfg, motion_time_s=10.0,
                                                               output_step_s=dt), [32.4, 60.0],
                                   jack_only=True)
        g[dt] = min_reaction_beyond(th, FA, theta_R)
    assert np.abs(g[1e308] - g[0.0025]).max() < 300.0


# ---------------------------------------------------------------------------------------------
# 2. a crane that tips unloaded is refused before any work; no negative capacity in a chart
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("change", [
    lambda d: d["chassis"].__setitem__("weight_N", 20000.0),  # plausible, but too light
    lambda d: d["points"].__setitem__("jack_front_m", [1.5, -1.77]),  # jack behind the slew axis
], ids=["light-chassis", "front-jack-behind-slew-axis"])
def test_2_unloaded_crane_that_tips(tmp_path, out, change):
    path = mutated(tmp_path, "tips", change)
    before = snapshot(out)
    assert_one_line(cli("validate", path), 2, "chassis.weight_N", "unloaded crane tips")
    res = cli("sweep", path, *FAST, "--out", out)
    assert_one_line(res, 2, "tips: ", "chassis.weight_N", "unloaded crane tips")
    assert "simulations" not in res.output
    assert not (out / "tips").exists()
    res = cli("simulate", path, "--time", "10", "--no-plots", "--out", tmp_path / "s")
    assert_one_line(res, 2, "chassis.weight_N")
    assert snapshot(out) == before


def test_2_unloaded_moment_against_the_jack_reaction(cfg, model):
    """Second formulation: a slow rigid run with a 1 N hook load gives F_A (eq. 21); at rest
    F_A · A = M0(θ) − W (x_C − x_B), so M0 from the closed form must match F_A · A + W·arm."""
    from flexcrane_cli.charts.preflight import unloaded_moment_Nm
    from flexcrane_cli.dynamics.simulate import settings_from_config, simulate

    rigid = model.as_rigid()
    r = simulate(rigid, settings_from_config(cfg, motion_time_s=300.0, load_kN=1e-3,
                                             output_step_s=1.0))
    geo = rigid.geometry
    idx = np.arange(30, len(r.t) - 30, 10)  # off the 15 s ramps
    x_load = geo.A0[0] + geo.tip_station * np.cos(r.theta[idx])
    from_run = r.F_A_N[idx] * geo.arm_jacks_m + 1.0 * (x_load - geo.jack_front[0])
    closed = unloaded_moment_Nm(rigid, r.theta[idx])
    np.testing.assert_allclose(closed, from_run, rtol=2e-4)


def test_2_chart_never_holds_negative_or_non_finite_capacity():
    from flexcrane_cli.dynamics.simulate import SimulationError
    from flexcrane_cli.run.sweep import verify_capacities

    ok = pd.DataFrame(dict(curve=["static", "dynamic", "manufacturer"], direction=["", "up", ""],
                           motion_time_s=[np.nan, 10.0, np.nan], radius_m=[12.0, 12.0, 12.0],
                           tipping_load_kN=[70.0, 60.0, np.nan], rated_load_kN=[46.7, 40.0, 30.0]))
    verify_capacities(ok)
    for col, bad in (("tipping_load_kN", -1.0), ("tipping_load_kN", np.inf), ("rated_load_kN", np.nan)):
        df = ok.copy()
        df.loc[1, col] = bad
        with pytest.raises(SimulationError, match="dynamic 10 s up curve at R = 12 m"):
            verify_capacities(df)


def test_2_negative_capacity_is_never_published(out, monkeypatch):
    """Should a capacity come out negative anyway (here: the static curve, injected), the
    config fails with exit 1 and its earlier chart stays as it was."""
    import flexcrane_cli.charts.chart as chart

    real = chart.static_tipping_load_N
    monkeypatch.setattr(chart, "static_tipping_load_N", lambda m, th: -real(m, th))
    before = snapshot(out)
    res = cli("sweep", CONFIG, *FAST, "--out", out)
    assert_one_line(res, 1, "coles930: static curve at R = 12 m", "is not a capacity")
    assert snapshot(out) == before


# ---------------------------------------------------------------------------------------------
# 3. non-finite intermediate results
# ---------------------------------------------------------------------------------------------
def test_3_huge_chassis_weight_is_implausible(tmp_path, out):
    path = mutated(tmp_path, "heavy", lambda d: d["chassis"].__setitem__("weight_N", 1e308))
    before = snapshot(out)
    assert_one_line(cli("validate", path), 2, "chassis.weight_N", "1e+308", "plausible range")
    assert_one_line(cli("sweep", path, *FAST, "--out", out), 2, "chassis.weight_N")
    assert snapshot(out) == before


def test_3_non_finite_result_names_the_key(cfg, model):
    from dataclasses import replace

    from flexcrane_cli.dynamics.simulate import SimulationError, settings_from_config, simulate

    bad = replace(model.as_rigid(), chassis_weight_N=np.inf)
    with pytest.raises(SimulationError, match="non-finite jack reaction.*chassis.weight_N"):
        simulate(bad, settings_from_config(cfg, motion_time_s=10.0))


def test_3_non_finite_jack_reaction_is_a_numerical_failure(out, monkeypatch, tmp_path):
    import flexcrane_cli.dynamics.simulate as sim

    before = snapshot(out)
    monkeypatch.setattr(sim, "jack_rear_from_invariants", lambda *a, **k: np.full(len(a[1]), np.inf))
    monkeypatch.setattr(sim, "_resultant_moments",  # the compiled engine's F_A path
                        lambda model, eom, t, xs, m, points=None: (  # moments, witness
                            np.full((len(m), 1, len(t)), np.inf), np.zeros((len(m), len(t), 4))))
    res = cli("sweep", CONFIG, *FAST, "--out", out)
    assert res.exit_code == 1
    assert "non-finite jack reaction F_A" in res.output and "Traceback" not in res.output
    assert snapshot(out) == before
    monkeypatch.setattr(sim, "jack_rear_eq21", lambda *a, **k: np.full(len(a[1]), np.inf))
    res = cli("simulate", "--time", "10", "--rigid", "--no-plots", "--out", tmp_path / "s")
    assert_one_line(res, 1, "non-finite jack reaction F_A")
    assert not (tmp_path / "s" / "history.csv").exists()


# ---------------------------------------------------------------------------------------------
# 4. a check never writes into its reference
# ---------------------------------------------------------------------------------------------
def test_4_check_never_writes_into_the_reference(out, tmp_path, monkeypatch):
    before = snapshot(out)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)  # where the default --out (charts) would be
    # --out left at its default: compare only (and the comparison fails: 30 s is not stored)
    res = cli("sweep", CONFIG, "--times", "30", "--directions", "up", "--radii", "12", "--rigid",
              "--jobs", "1", "--check", out)
    assert res.exit_code == 1 and "--check" in res.output and "nothing written" in res.output
    assert snapshot(out) == before
    assert list(cwd.iterdir()) == []
    # --out equal to the reference: refused before any work
    res = cli("sweep", CONFIG, *FAST, "--check", out, "--out", out)
    assert_one_line(res, 2, "--out", "never writes into its reference")
    assert snapshot(out) == before
    # a matching check with --out elsewhere writes there only
    res = cli("sweep", CONFIG, *FAST, "--check", out, "--out", tmp_path / "new")
    assert res.exit_code == 0, res.output
    assert snapshot(out) == before
    help_ = cli("sweep", "--help")
    assert "never writes into DIR" in " ".join(help_.output.replace("│", " ").split())


# ---------------------------------------------------------------------------------------------
# 5. all-or-nothing chart directory, one writer at a time
# ---------------------------------------------------------------------------------------------
def test_5_interrupt_leaves_previous_set_and_message_is_true(out, monkeypatch):
    import flexcrane_cli.io.commit as output

    before = snapshot(out)
    real = output.os.rename
    calls = {"n": 0}

    def interrupted_rename(src, dst):
        calls["n"] += 1
        if calls["n"] == 2:  # between moving the old set aside and the new one in
            raise KeyboardInterrupt
        return real(src, dst)

    monkeypatch.setattr(output.os, "rename", interrupted_rename)
    res = cli("sweep", CONFIG, *FAST[:-1], "--out", out)
    assert res.exit_code == 130 and "no partial output was written" in res.output
    monkeypatch.undo()
    assert snapshot(out) == before


# ---------------------------------------------------------------------------------------------
# 6. SIGTERM like Ctrl-C; stale staging of dead runs is removed
# ---------------------------------------------------------------------------------------------
def test_6_stale_staging_of_dead_runs_removed(out):
    """What dead runs left is removed, once it carries crane-chart's marks (the staging marker;
    the new-folder prefix with product files only); a look-alike without them is left alone."""
    for staging in (out / ".staging-deadrun", out / "coles930" / ".staging-report"):
        (staging / "files").mkdir(parents=True)
        (staging / ".crane-chart-staging").write_text("crane-chart staging directory\n")
        (staging / "files" / "report.html").write_text("<html></html>")
    (out / ".crane-chart-new-coles930-dead").mkdir()
    (out / ".crane-chart-new-coles930-dead" / "load_chart.csv").write_text("curve\n")
    (out / ".staging-mine" / "files").mkdir(parents=True)  # no marker: not ours
    res = cli("sweep", CONFIG, *FAST, "--out", out)
    assert res.exit_code == 0, res.output
    assert ".staging-mine" in res.output and "left alone" in res.output
    assert sorted(p.name for p in out.iterdir()) == [".staging-mine", "coles930"]
    assert sorted(p.name for p in (out / "coles930").iterdir()) == \
        ["load_chart.csv", "load_chart.png", "manifest.json", "range_diagram.png", "rated_chart.csv",
         "rated_chart.png", "run_log.json"]


# ---------------------------------------------------------------------------------------------
# 7. the manifest hashes the bytes that were used
# ---------------------------------------------------------------------------------------------
def test_7_config_edited_mid_run(tmp_path, monkeypatch):
    import flexcrane_cli.run.sweep as sweep_mod

    path = tmp_path / "crane.yaml"
    original = CONFIG.read_bytes()
    path.write_bytes(original)
    real = sweep_mod.run_curve_safely

    def editing(task):
        path.write_text(original.decode().replace("weight_N: 200000.0", "weight_N: 250000.0"))
        return real(task)

    monkeypatch.setattr(sweep_mod, "run_curve_safely", editing)
    res = cli("sweep", path, *FAST, "--out", tmp_path / "o")
    assert res.exit_code == 0, res.output
    man = json.loads((tmp_path / "o" / "crane" / "manifest.json").read_text())
    assert man["config_sha256"] == hashlib.sha256(original).hexdigest()
    assert man["config_sha256"] != hashlib.sha256(path.read_bytes()).hexdigest()
    csv = (tmp_path / "o" / "crane" / "load_chart.csv").read_bytes()
    assert man["files_sha256"]["load_chart.csv"] == hashlib.sha256(csv).hexdigest()


# ---------------------------------------------------------------------------------------------
# 8. one bad config never stops the batch
# ---------------------------------------------------------------------------------------------
def test_8_bad_configs_reported_by_name_others_finish(tmp_path, out):
    big = tmp_path / "bigint.yaml"
    big.write_text(CONFIG.read_text().replace("hook_load_kN: 32.4", "hook_load_kN: " + "9" * 5000))
    null = mutated(tmp_path, "nullsf", lambda d: d["chart"].__setitem__("safety_factor", None))
    before = snapshot(out)
    res = cli("validate", big, null, CONFIG)
    assert res.exit_code == 2 and "internal error" not in res.output
    lines = error_lines(res)
    assert len(lines) == 2 and "bigint.yaml" in lines[0] and "digits" in lines[0]
    assert "nullsf.yaml" in lines[1] and "chart.safety_factor: null" in lines[1]
    assert "coles930.yaml: ok" in res.output
    res = cli("sweep", big, null, CONFIG, *FAST, "--out", out)
    assert res.exit_code == 1 and "Traceback" not in res.output and "internal error" not in res.output
    lines = error_lines(res)
    assert len(lines) == 2 and lines[0].startswith("error: bigint: ") and "digits" in lines[0]
    assert lines[1].startswith("error: nullsf: ") and "chart.safety_factor: null" in lines[1]
    assert not (out / "bigint").exists() and not (out / "nullsf").exists()
    assert set(snapshot(out)) == set(before)  # coles930 rewritten, nothing else


def test_8_disk_full_reported_by_name_others_finish(tmp_path, out, monkeypatch):
    import errno

    import flexcrane_cli.io.commit as output

    other = tmp_path / "other.yaml"
    other.write_bytes(CONFIG.read_bytes())
    shutil.copytree(out / "coles930", out / "other")
    before = snapshot(out)
    real = output.atomic_save_figure
    calls = {"n": 0}

    def full_once(*a, **k):
        calls["n"] += 1
        if calls["n"] == 1:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(*a, **k)

    monkeypatch.setattr(output, "atomic_save_figure", full_once)
    res = cli("sweep", CONFIG, other, *FAST, "--out", out)
    assert res.exit_code == 1
    lines = error_lines(res)
    assert len(lines) == 1 and lines[0].startswith("error: coles930: ") and "No space left" in lines[0]
    after = snapshot(out)
    assert {k: v for k, v in after.items() if k.startswith("coles930")} == \
        {k: v for k, v in before.items() if k.startswith("coles930")}
    assert after["other/manifest.json"] != before["other/manifest.json"]  # the other one finished


def test_8_corrupt_check_csv_does_not_stop_the_batch(tmp_path, out):
    ref = tmp_path / "ref" / "coles930"
    ref.mkdir(parents=True)
    (ref / "load_chart.csv").write_bytes(b"\x00\xff\xfe garbage \x00")
    other = tmp_path / "other.yaml"
    other.write_bytes(CONFIG.read_bytes())
    shutil.copytree(out / "coles930", tmp_path / "ref" / "other")
    res = cli("sweep", CONFIG, other, *FAST, "--check", tmp_path / "ref")
    assert res.exit_code == 1
    lines = error_lines(res)
    assert len(lines) == 1 and "coles930: --check" in lines[0] and "not a load chart" in lines[0]
    assert "other: matches" in res.output


# ---------------------------------------------------------------------------------------------
# 9. output names stay inside --out
# ---------------------------------------------------------------------------------------------
def test_9_config_name_cannot_escape_out(tmp_path, out):
    dots = tmp_path / "...yaml"
    dots.write_bytes(CONFIG.read_bytes())
    parent_before = sorted(p.name for p in out.parent.iterdir())
    before = snapshot(out)
    res = cli("sweep", dots, CONFIG, *FAST, "--out", out)
    assert res.exit_code == 1
    lines = error_lines(res)
    assert len(lines) == 1 and "'..'" in lines[0] and "not a plain folder name" in lines[0]
    assert sorted(p.name for p in out.parent.iterdir()) == parent_before
    assert set(snapshot(out)) == set(before)


# ---------------------------------------------------------------------------------------------
# 10. clear errors instead of "internal error"
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("section, key, value, needle", [
    ("boom.section", "wall_thickness_m", 1e-300, "boom.section.wall_thickness_m"),
    ("boom", "density_kg_m3", 1e-300, "boom.density_kg_m3"),
    ("solver", "output_step_s", 1e-300, "solver.output_step_s"),
])
def test_10_implausible_values(tmp_path, out, section, key, value, needle):
    def change(d):
        node = d
        for part in section.split("."):
            node = node[part]
        node[key] = value

    path = mutated(tmp_path, "bad", change)
    before = snapshot(out)
    assert_one_line(cli("validate", path), 2, needle, "1e-300")
    assert_one_line(cli("sweep", path, *FAST, "--out", out), 2, needle)
    assert snapshot(out) == before


def test_10_grid_beyond_the_bound_found_by_validate(tmp_path, out):
    """9000 s is a plausible motion time, but its grid (10 steps per period of the 5.08 Hz boom
    mode) would exceed 200 000 steps: validate says so, sweep refuses before any work."""
    path = mutated(tmp_path, "slow", lambda d: d["motion"].update(times_s=[9000.0],
                                                                  ramp_s_by_time={}))
    before = snapshot(out)
    assert_one_line(cli("validate", path), 2, "motion.times_s[0]", "at most 200000")
    assert_one_line(cli("sweep", path, "--directions", "up", "--radii", "12", "--jobs", "1",
                        "--out", out), 2, "motion.times_s[0]", "output steps")
    assert snapshot(out) == before


@pytest.mark.parametrize("args, needle", [
    (["simulate", "--time", "1e9"], "--time"),
    (["simulate", "--time", "5000"], "--time"),
    (["simulate", "--load", "1e300"], "--load"),
    (["modes", "--load", "1e300"], "--load"),
    (["modes", "--step-deg", "1e-6"], "--step-deg"),
])
def test_10_resource_bounds_before_any_work(out, args, needle):
    before = snapshot(out)
    res = cli(*args, "--out", out)
    assert_one_line(res, 2, needle)
    assert snapshot(out) == before


def test_10_disk_full_in_simulate(tmp_path, monkeypatch):
    import errno

    import flexcrane_cli.io.atomic as output  # the single-file writers (write_csv calls it)

    dst = tmp_path / "sim"
    assert cli("simulate", "--time", "10", "--rigid", "--no-plots", "--out", dst).exit_code == 0
    before = snapshot(dst)

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(output, "atomic_write_text", full)
    res = cli("simulate", "--time", "10", "--rigid", "--no-plots", "--out", dst)
    assert_one_line(res, 1, "No space left on device", "history.csv")
    assert snapshot(dst) == before


def test_10_broken_pipe(tmp_path):
    import subprocess

    exe = shutil.which("crane-chart")
    p = subprocess.Popen([exe, "simulate", "--time", "10", "--rigid", "--no-plots", "--out",
                          str(tmp_path / "s")], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # `| head -0`
    err = p.stderr.read().decode()
    rc = p.wait(timeout=120)
    assert rc == 1 and "Traceback" not in err and "Exception ignored" not in err
    assert len([x for x in err.splitlines() if x.startswith("error:")]) == 1 and "broken pipe" in err
    assert (tmp_path / "s" / "history.csv").exists()


@pytest.mark.parametrize("content", [b"", b"\x89PNG\r\n\x1a\n\x00\x00binary", b"a,b,c\n1,2,3\n"],
                         ids=["empty", "binary", "wrong-columns"])
def test_10_check_against_a_file_that_is_no_chart(tmp_path, out, content):
    ref = tmp_path / "ref" / "coles930"
    ref.mkdir(parents=True)
    (ref / "load_chart.csv").write_bytes(content)
    before = snapshot(out)
    res = cli("sweep", CONFIG, *FAST, "--check", tmp_path / "ref")
    assert_one_line(res, 1, "coles930: --check", "not a load chart")
    assert snapshot(out) == before


# ---------------------------------------------------------------------------------------------
# 11. duplicates
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("opt, value", [("--radii", "12,12"), ("--times", "10,10.0"),
                                        ("--directions", "up,up")])
def test_11_duplicate_options_rejected(out, opt, value):
    before = snapshot(out)
    args = {"--radii": "12", "--times": "10", "--directions": "up"} | {opt: value}
    res = cli("sweep", CONFIG, *[x for kv in args.items() for x in kv], "--rigid", "--jobs", "1",
              "--quiet", "--out", out)
    assert_one_line(res, 2, opt, "given twice")
    assert snapshot(out) == before


def test_11_check_against_a_chart_with_duplicate_rows(tmp_path, out):
    ref = tmp_path / "ref" / "coles930"
    ref.mkdir(parents=True)
    df = pd.read_csv(out / "coles930" / "load_chart.csv")
    pd.concat([df, df.iloc[[1]]]).to_csv(ref / "load_chart.csv", index=False)
    res = cli("sweep", CONFIG, *FAST, "--check", tmp_path / "ref")
    assert res.exit_code == 1 and "Traceback" not in res.output
    assert "appears more than once in the stored chart" in res.output


# ---------------------------------------------------------------------------------------------
# 12. --version alone; config size limit
# ---------------------------------------------------------------------------------------------
def test_12_version_alone():
    import subprocess

    from flexcrane_cli import __version__

    res = subprocess.run([shutil.which("crane-chart"), "--version"], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0 and res.stdout.strip() == __version__


def test_12_oversized_yaml_refused_quickly(tmp_path, out):
    import time

    from flexcrane_cli.config.reading import MAX_CONFIG_BYTES

    path = tmp_path / "huge.yaml"
    path.write_bytes(CONFIG.read_bytes() + b"#" + b"x" * MAX_CONFIG_BYTES + b"\n")
    before = snapshot(out)
    t0 = time.perf_counter()
    assert_one_line(cli("validate", path), 2, "huge.yaml", f"at most {MAX_CONFIG_BYTES} bytes")
    assert time.perf_counter() - t0 < 2.0
    assert_one_line(cli("sweep", path, *FAST, "--out", out), 2, "huge")
    assert snapshot(out) == before
