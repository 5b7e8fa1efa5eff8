"""Sweep progress from the first second, and a main command that leaves the git tree clean."""
from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flexcrane_cli.charts.chart import run_task
from flexcrane_cli.charts.plan import BuiltCrane, curve_tasks
from flexcrane_cli.cli import app
from flexcrane_cli.run.sweep import RUN_LOG_NAME

REPO = Path(__file__).resolve().parents[1]
runner = CliRunner()


def test_run_task_reports_every_batch(cfg):
    """The task reports its start, every batched integration (counts rising to the totals it
    returns) and the validity run, so a sweep can show progress long before a curve is done."""
    from flexcrane_cli.charts.chart import with_overrides

    small = with_overrides(cfg, times_s=[10.0], directions=["up"], radii_m=[14.0], tolerance_kN=2.0)
    (task,) = curve_tasks(BuiltCrane.build(small), "full")
    events = []
    res = run_task(task, events.append)
    kinds = [e["event"] for e in events]
    assert kinds[0] == "start" and kinds[-1] == "validity"
    batches = [e for e in events if e["event"] == "batch"]
    assert [e["n_batches"] for e in batches] == list(range(1, res["n_batches"] + 1))
    assert batches[0]["n_simulations"] == 1  # the unloaded run (docs/standing.md)
    assert batches[1]["n_simulations"] == 3  # and the two rigid runs of the first guess
    sims = [e["n_simulations"] for e in batches]
    assert sims == sorted(sims) and sims[-1] <= res["n_simulations"]
    assert all(e["label"] == "10 s up" for e in events)
    times = [e["elapsed_s"] for e in events]
    assert times == sorted(times)


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_sweep_prints_progress_before_a_curve_is_done(tmp_path, jobs):
    res = runner.invoke(app, ["sweep", "configs/coles930.yaml", "--times", "10", "--directions",
                              "up,down", "--radii", "14", "--rigid", "--jobs", jobs,
                              "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    first_done = next(i for i, ln in enumerate(lines) if ln.startswith("[1/5]"))
    assert lines[0].startswith("coles930: 5 chart curves (10 s up, 10 s down, 10 s from_radius, "
                               "10 s to_radius, 10 s lmi_stop)")
    before = lines[:first_done]
    assert any("10 s up: started" in ln for ln in before) or any("10 s down: started" in ln for ln in before)
    assert any("batch 2 done, 3 simulations" in ln for ln in before)  # unloaded + 2 rigid runs


def test_manifest_is_reproducible_and_timings_are_untracked(tmp_path):
    """Two runs of the same sweep give byte-identical tracked artifacts (manifest, CSVs, PNGs); the
    wall times go to run_log.json, which git ignores."""
    args = ["sweep", "configs/coles930.yaml", "--times", "10", "--directions", "up", "--radii",
            "9,14", "--rigid", "--jobs", "1", "--quiet"]
    out = []
    for k in range(2):
        res = runner.invoke(app, [*args, "--out", str(tmp_path / str(k))])
        assert res.exit_code == 0, res.output
        out.append(tmp_path / str(k) / "coles930")
    for name in ("manifest.json", "load_chart.csv", "rated_chart.csv", "load_chart.png", "rated_chart.png"):
        assert (out[0] / name).read_bytes() == (out[1] / name).read_bytes(), name
    man = json.loads((out[0] / "manifest.json").read_text())
    assert "wall_time_s" not in man and all("wall_s" not in t for t in man["tasks"])
    log = json.loads((out[0] / RUN_LOG_NAME).read_text())
    assert log["wall_time_s"] > 0 and [t["label"] for t in log["tasks"]] == ["10 s up", "10 s from_radius"]
    git = shutil.which("git")
    if git is None or not (REPO / ".git").exists():
        pytest.skip("not a git checkout")
    ignored = subprocess.run([git, "check-ignore", "-q", f"charts/coles930/{RUN_LOG_NAME}"],
                             cwd=REPO, capture_output=True)
    assert ignored.returncode == 0, "run_log.json must be ignored by git"
    tracked = subprocess.run([git, "check-ignore", "-q", "charts/coles930/manifest.json"],
                             cwd=REPO, capture_output=True)
    assert tracked.returncode == 1
