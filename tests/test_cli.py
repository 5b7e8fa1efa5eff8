"""CLI paths through typer's runner, and the installed console script."""
from __future__ import annotations

import shutil
import subprocess

import pandas as pd
import pytest
from typer.testing import CliRunner

from flexcrane_cli.cli import app

runner = CliRunner()
HISTORY_COLUMNS = ["t_s", "theta_deg", "radius_m", "piston_force_N", "F_A_N", "defl_node3_s2.00m_m",
                   "defl_node8_s10.95m_m", "defl_node13_s19.50m_m", "swing_deg", "rope_tension_N",
                   "quasi_static_defl_node13_s19.50m_m"]


def test_simulate_builtin_writes_history_and_plots(tmp_path):
    out = tmp_path / "sim"
    res = runner.invoke(app, ["simulate", "--time", "10", "--out", str(out)])
    assert res.exit_code == 0, res.output
    df = pd.read_csv(out / "history.csv")
    assert set(HISTORY_COLUMNS) <= set(df.columns)
    assert df["t_s"].iloc[-1] == pytest.approx(10.0)
    assert df["theta_deg"].iloc[0] == pytest.approx(0.0, abs=1e-9)
    assert df["theta_deg"].iloc[-1] == pytest.approx(75.0, abs=1e-6)
    for name in ("piston_force.png", "deflections.png", "tip_response.png", "tipping.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "peak piston force" in res.output and "minimum F_A" in res.output
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_simulate_rigid_down_config_path(tmp_path):
    out = tmp_path / "sim"
    res = runner.invoke(app, ["simulate", "configs/coles930.yaml", "--time", "30", "--direction",
                              "down", "--rigid", "--no-plots", "--out", str(out)])
    assert res.exit_code == 0, res.output
    df = pd.read_csv(out / "history.csv")
    assert (df["defl_node13_s19.50m_m"] == 0).all()
    assert df["theta_deg"].iloc[-1] == pytest.approx(0.0, abs=1e-6)
    assert "rigid boom" in res.output


@pytest.mark.parametrize("args, key", [
    (["--direction", "sideways"], "--direction"),
    (["--time", "-3"], "--time"),
    (["--load", "0"], "--load"),
    (["--time", "2", "--ramp", "1.5"], "--ramp"),
])
def test_simulate_bad_options_exit_2(tmp_path, args, key):
    out = tmp_path / "sim"
    res = runner.invoke(app, ["simulate", *args, "--out", str(out)])
    assert res.exit_code == 2
    assert key in res.output and "Traceback" not in res.output
    assert not out.exists() or not any(out.iterdir())


def test_modes_table(tmp_path):
    res = runner.invoke(app, ["modes", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    boom = pd.read_csv(tmp_path / "boom_modes.csv")
    tip = boom[boom.family == "bending_tip_span"].sort_values("mode")
    assert tip.fe_frequency_Hz.iloc[0] == pytest.approx(5.1, abs=0.1)  # regression values
    loaded = pd.read_csv(tmp_path / "loaded_modes.csv")
    assert loaded.f2_Hz.iloc[0] == pytest.approx(1.3, abs=0.1)


def test_schema_is_json():
    import json

    res = runner.invoke(app, ["schema"])
    assert res.exit_code == 0
    assert "boom" in json.loads(res.output)["properties"]


def test_installed_console_script(tmp_path):
    exe = shutil.which("crane-chart")
    assert exe, "the console script crane-chart is not installed"
    help_ = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
    assert help_.returncode == 0 and "simulate" in help_.stdout
    out = tmp_path / "s"
    run = subprocess.run([exe, "simulate", "--time", "10", "--no-plots", "--out", str(out)],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert (out / "history.csv").exists()


@pytest.mark.parametrize("command, must_name", [
    ([], ["simulate", "sweep", "Exit codes", "Example"]),
    (["simulate"], ["history.csv", "piston_force.png", "deflections.png", "tip_response.png",
                    "tipping.png", "[default: 10.0]", "in s", "in kN", "Exit codes", "Example"]),
    (["modes"], ["boom_modes.csv", "loaded_modes.csv", "[Hz]", "Exit codes", "Example"]),
    (["sweep"], ["load_chart.csv", "load_chart.png", "rated_chart.csv", "rated_chart.png",
                 "range_diagram.png", "manifest.json", "run_log.json", "default: charts", "Exit codes", "Example"]),
    (["validate"], ["Exit codes", "Example"]),
    (["schema"], ["Exit codes", "Example"]),
    (["luffing-time"], ["safe_luffing_time.csv", "safe_luffing_time.png", "[s]", "Defaults",
                        "Exit codes", "Example"]),
    (["report"], ["report.html", "Defaults", "Exit codes", "Example"]),
])
def test_help_reads_like_a_manual(command, must_name):
    """Every command's --help says what it writes, its defaults and units, the exit codes and
    an example; boolean switches are shown as flags, not as <bool> values."""
    res = runner.invoke(app, [*command, "--help"], terminal_width=100)
    assert res.exit_code == 0, res.output
    for text in must_name:
        assert text in res.output, (command, text)
    assert "<bool>" not in res.output
    for flag in {"simulate": ["--rigid", "--no-plots"], "sweep": ["--rigid", "--quiet"]}.get(
            (command or [""])[0], []):
        assert any(line.split()[:1] == [flag] for line in res.output.splitlines()), flag
