"""`crane-chart sweep`: artifacts, determinism over --jobs, batch exit codes, --check, Ctrl-C."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from typer.testing import CliRunner

from flexcrane_cli.cli import app

runner = CliRunner()
REPO = Path(__file__).resolve().parents[1]
SMALL = ["--times", "10", "--directions", "up", "--radii", "9,14", "--quiet"]


def _sweep(*args):
    return runner.invoke(app, ["sweep", *args])


@pytest.fixture(scope="module")
def small_chart(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    res = _sweep("configs/coles930.yaml", *SMALL, "--jobs", "1", "--out", str(out))
    assert res.exit_code == 0, res.output
    return out / "coles930"


def test_artifacts(small_chart, cfg):
    df = pd.read_csv(small_chart / "load_chart.csv")
    for col in ("curve", "direction", "motion_time_s", "radius_m", "theta_deg", "tipping_load_kN",
                "rated_load_kN", "governing_curve"):
        assert col in df.columns
    assert set(df.curve) == {"static", "dynamic", "envelope"}
    env = df[df.curve == "envelope"].set_index("radius_m")
    for r in (9.0, 14.0):
        at = df[(df.radius_m == r) & (df.curve != "envelope")]
        assert env.loc[r, "tipping_load_kN"] == pytest.approx(at.tipping_load_kN.min())
    lim = cfg.chart.structural_limit_kN
    np.testing.assert_allclose(df.rated_load_kN, np.minimum(df.tipping_load_kN / 1.5, lim), rtol=1e-5)
    man = json.loads((small_chart / "manifest.json").read_text())
    assert man["n_simulations"] > 0 and len(man["config_sha256"]) == 64
    assert man["largest_bracket_kN"] <= 0.1 + 1e-9
    assert (small_chart / "load_chart.png").read_bytes()[:4] == b"\x89PNG"


def test_jobs_do_not_change_numbers(small_chart, tmp_path):
    res = _sweep("configs/coles930.yaml", *SMALL[:-1], "--times", "10", "--directions", "up,down",
                 "--jobs", "2", "--out", str(tmp_path))
    assert res.exit_code == 0, res.output
    two = pd.read_csv(tmp_path / "coles930" / "load_chart.csv")
    one = pd.read_csv(small_chart / "load_chart.csv")
    up = two[(two.curve == "dynamic") & (two.direction == "up")].reset_index(drop=True)
    ref = one[one.curve == "dynamic"].reset_index(drop=True)
    # the same curves (full range up, start at R); only the coverage text differs
    pd.testing.assert_frame_equal(up.drop(columns="rating_basis"), ref.drop(columns="rating_basis"))


def test_check_passes_and_fails(small_chart, tmp_path):
    stored = small_chart.parent
    res = _sweep("configs/coles930.yaml", *SMALL, "--jobs", "1", "--out", str(tmp_path / "a"),
                 "--check", str(stored))
    assert res.exit_code == 0, res.output
    bad = tmp_path / "stored" / "coles930"
    bad.mkdir(parents=True)
    df = pd.read_csv(small_chart / "load_chart.csv")
    df.loc[df.curve == "dynamic", "tipping_load_kN"] *= 1.05
    df.to_csv(bad / "load_chart.csv", index=False)
    res = _sweep("configs/coles930.yaml", *SMALL, "--jobs", "1", "--out", str(tmp_path / "b"),
                 "--check", str(tmp_path / "stored"))
    assert res.exit_code == 1
    assert "--check" in res.output


def test_batch_reports_failing_config_and_finishes_others(tmp_path):
    data = yaml.safe_load((REPO / "configs/coles930.yaml").read_text())
    data["boom"]["youngs_modulus_Pa"] = -1.0
    bad = tmp_path / "broken.yaml"
    bad.write_text(yaml.safe_dump(data))
    res = _sweep("configs/coles930.yaml", str(bad), *SMALL, "--rigid", "--jobs", "1",
                 "--out", str(tmp_path / "out"))
    assert res.exit_code == 1
    assert "broken" in res.output and "youngs_modulus_Pa" in res.output
    assert "Traceback" not in res.output
    assert (tmp_path / "out" / "coles930" / "load_chart.csv").exists()
    assert not (tmp_path / "out" / "broken").exists()


def test_interrupted_sweep_leaves_previous_artifacts(small_chart, tmp_path, monkeypatch):
    import shutil

    import flexcrane_cli.run.sweep as sweep_mod

    out = tmp_path / "out"
    shutil.copytree(small_chart.parent, out)
    before = {p.name: p.read_bytes() for p in (out / "coles930").iterdir()}
    calls = {"n": 0}
    real = sweep_mod.run_curve_safely

    def interrupting(task):
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(sweep_mod, "run_curve_safely", interrupting)
    res = _sweep("configs/coles930.yaml", "--times", "10", "--directions", "up,down", "--radii",
                 "9,14", "--rigid", "--jobs", "1", "--out", str(out))
    assert res.exit_code == 130
    after = {p.name: p.read_bytes() for p in (out / "coles930").iterdir()}
    assert after == before


def test_unwritable_output_reported_before_simulating(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    res = _sweep("configs/coles930.yaml", *SMALL, "--out", str(blocker / "sub"))
    assert res.exit_code == 2
    assert "not" in res.output.lower()


@pytest.mark.parametrize("args, key", [(["--times", "ten"], "--times"),
                                       (["--directions", "left"], "--directions"),
                                       (["--radii", "30"], "--radii"),
                                       (["--tolerance-kN", "-1"], "--tolerance-kN"),
                                       (["--jobs", "0"], "--jobs")])
def test_bad_sweep_options(tmp_path, args, key):
    res = _sweep(*args, "--out", str(tmp_path))
    assert res.exit_code == 2 and key in res.output and "Traceback" not in res.output


def test_repository_charts_are_reproduced(tmp_path):
    """charts/coles930/ holds the artifacts of the README's main command; a fresh sweep matches."""
    res = _sweep("configs/coles930.yaml", "--quiet", "--out", str(tmp_path), "--check",
                 str(REPO / "charts"))
    assert res.exit_code == 0, res.output


def test_manufacturer_chart_beside_results(tmp_path):
    data = yaml.safe_load((REPO / "configs/coles930.yaml").read_text())
    data["chart"]["manufacturer_kN"] = {6.0: 80.0, 10.0: 45.0, 14.0: 25.0}
    path = tmp_path / "withman.yaml"
    path.write_text(yaml.safe_dump(data))
    res = _sweep(str(path), "--times", "10", "--directions", "up", "--radii", "9,14", "--rigid",
                 "--jobs", "1", "--quiet", "--out", str(tmp_path / "o"))
    assert res.exit_code == 0, res.output
    df = pd.read_csv(tmp_path / "o" / "withman" / "load_chart.csv")
    man = df[df.curve == "manufacturer"]
    assert list(man.radius_m) == [6.0, 10.0, 14.0]
    dyn = df[(df.curve == "dynamic") & (df.radius_m == 14.0)].iloc[0]
    assert dyn.manufacturer_kN == pytest.approx(25.0)
    assert dyn.ratio_to_manufacturer == pytest.approx(dyn.tipping_load_kN / 25.0)
    at9 = df[(df.curve == "static") & (df.radius_m == 9.0)].iloc[0]
    assert at9.manufacturer_kN == pytest.approx(45.0 + (80.0 - 45.0) * 0.25)


def test_rigid_and_flexible_30s_curves_close(cfg, model):
    """Where the tipping loads are within the crane's range (R >= 10 m, < 100 kN) the flexible
    30 s chart (the stored, reproduced one) lies within 4 % below the rigid one."""
    from flexcrane_cli.dynamics.simulate import settings_from_config
    from flexcrane_cli.charts.tipping import rigid_tipping_loads_kN

    df = pd.read_csv(REPO / "charts" / "coles930" / "load_chart.csv")
    radii = np.arange(10.0, 18.0)
    for d in ("up", "down"):
        flex = df[(df.motion == "full") & (df.motion_time_s == 30) & (df.direction == d)]
        flex = flex.set_index("radius_m").loc[radii, "tipping_load_kN"].to_numpy()
        rigid = rigid_tipping_loads_kN(model, settings_from_config(cfg, motion_time_s=30.0, direction=d), radii)
        assert np.all(np.abs(flex / rigid - 1) < 0.04)
        assert np.all(flex <= rigid * 1.001)


def test_figures_drawn_by_the_workers_are_the_ones_drawn_here(tmp_path, monkeypatch):
    """With more than one job the chart figures are rendered in worker processes
    (run/sweep._render_chart_figures, docs/speed.md): two configs, every file of both folders
    byte for byte as the one-process sweep writes it (run_log.json holds timings); and when the
    pool fails the sweep draws them itself, the same bytes again."""
    import flexcrane_cli.run.sweep as sweep_mod

    other = tmp_path / "demo.yaml"
    other.write_bytes((REPO / "configs" / "demo_rear_pull.yaml").read_bytes())
    args = ["configs/coles930.yaml", str(other), "--rigid", "--times", "10", "--directions", "up",
            "--radii", "9,13", "--quiet"]
    seen = []
    real_finish = sweep_mod._finish

    def finish(*a, **k):
        seen.append(a[-1] is not None)  # pngs: drawn by the workers
        return real_finish(*a, **k)

    monkeypatch.setattr(sweep_mod, "_finish", finish)
    assert _sweep(*args, "--jobs", "2", "--out", str(tmp_path / "two")).exit_code == 0
    assert seen == [True, True]
    assert _sweep(*args, "--jobs", "1", "--out", str(tmp_path / "one")).exit_code == 0
    assert seen[2:] == [False, False]

    class Broken:
        def __init__(self, jobs):
            pass

        def run(self, fn, tasks):
            raise RuntimeError("no pool")
            yield

    monkeypatch.setattr(sweep_mod, "ProcessExecutor", Broken)
    assert _sweep(*args, "--jobs", "2", "--out", str(tmp_path / "fallback")).exit_code == 0
    assert seen[4:] == [False, False]

    def files(root):
        return {p.relative_to(root): p.read_bytes() for p in sorted(root.rglob("*"))
                if p.is_file() and p.name != "run_log.json"}

    one = files(tmp_path / "one")
    assert len([k for k in one if k.suffix == ".png"]) == 6
    assert files(tmp_path / "two") == one == files(tmp_path / "fallback")


def test_curves_go_to_the_workers_longest_first(tmp_path):
    """The order of the work (docs/speed.md, round 3): by the last run's times in the chart
    folder when every curve has one, else by motion time; a missing or broken run_log.json
    only falls back. Mutation: ordering by the last times ascending fails the first assert."""
    from types import SimpleNamespace as Task

    from flexcrane_cli.run.sweep import _last_task_seconds, _longest_first

    flat = [(0, Task(label="30 s up", motion_time_s=30.0)),
            (0, Task(label="10 s lmi_stop", motion_time_s=10.0)),
            (1, Task(label="10 s up", motion_time_s=10.0))]
    last = [{"30 s up": 1.0, "10 s lmi_stop": 2.5}, {"10 s up": 0.5}]
    assert _longest_first(flat, last) == [1, 0, 2]
    assert _longest_first(flat, [last[0], {}]) == [0, 1, 2]  # one unknown: the motion times
    folder = tmp_path / "crane"
    folder.mkdir()
    assert _last_task_seconds(tmp_path, "crane") == {}  # no log yet
    (folder / "run_log.json").write_text(json.dumps(
        {"tasks": [{"label": "30 s up", "wall_s": 2.0}, {"label": "10 s up", "wall_s": 1.5}]}))
    assert _last_task_seconds(tmp_path, "crane") == {"30 s up": 2.0, "10 s up": 1.5}
    for broken in ("{", '{"tasks": 3}', '{"tasks": [{"label": "x"}]}', "[]"):
        (folder / "run_log.json").write_text(broken)
        assert _last_task_seconds(tmp_path, "crane") == {}
    assert _last_task_seconds(None, "crane") == {}
    (folder / "run_log.json").unlink()
    os.mkfifo(folder / "run_log.json")  # nobody writes it: reading must not block
    assert _last_task_seconds(tmp_path, "crane") == {}


def _square(x):
    return x * x


def test_while_waiting_runs_once_while_the_workers_compute():
    """executor.run's ``while_waiting`` (the sweep imports its figure modules there, docs/speed.md
    round 3): called once, in this process, after every task is handed out and before the
    first result is taken (process pool), after the last task (serial); the same results."""
    import os

    from flexcrane_cli.run.executor import ProcessExecutor, SerialExecutor

    for executor, expected in ((ProcessExecutor(2), ["waiting", 0, 1, 2]),
                               (SerialExecutor(), [0, 1, 2, "waiting"])):
        events, pids = [], []

        def mark():
            events.append("waiting")
            pids.append(os.getpid())

        got = {}
        for i, r in executor.run(_square, [1, 2, 3], mark):
            events.append(i)
            got[i] = r
        assert got == {0: 1, 1: 4, 2: 9} and pids == [os.getpid()]
        assert [e if e == "waiting" else 0 for e in events] == [
            e if e == "waiting" else 0 for e in expected]
