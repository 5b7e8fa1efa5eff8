"""The dask.distributed engine: same results as the local pool, cancellation, bad scheduler."""
from __future__ import annotations

import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from flexcrane_cli.cli import app
from flexcrane_cli.run.executor import ProcessExecutor, run_all
from flexcrane_cli.run.executor_dask import DaskExecutor

distributed = pytest.importorskip("distributed")

REPO = Path(__file__).resolve().parents[1]
FAMILY = REPO / "configs" / "coles930_family.yaml"
SMALL = ["--rigid", "--times", "10", "--directions", "up", "--radii", "6,14", "--quiet"]
FAMILY_ARGS = [*SMALL, "--slew", "front,360"]  # the sector tasks go through the engine too
runner = CliRunner()


def _csvs(root: Path) -> dict:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*.csv"))}


@pytest.fixture(scope="module")
def local_family(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    res = runner.invoke(app, ["sweep", str(FAMILY), *FAMILY_ARGS, "--jobs", "2", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return _csvs(out)


@pytest.mark.parametrize("processes", [False, True])
def test_family_on_local_cluster_is_byte_identical(local_family, tmp_path, processes):
    """The 3 x 2 example family: every CSV (member and sector charts, family summary)
    byte-identical."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=processes,
                                  dashboard_address=None) as cluster:
        res = runner.invoke(app, ["sweep", str(FAMILY), *FAMILY_ARGS, "--scheduler", cluster.scheduler_address,
                                  "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    got = _csvs(tmp_path)
    assert sum(k.endswith("sector_chart.csv") for k in got) == 6 and got == local_family


def test_env_var_selects_the_cluster(tmp_path, monkeypatch):
    """FLEXCRANE_SCHEDULER instead of --scheduler; flexible boom, one curve and radius; the
    progress lines are the local engine's."""
    args = ["sweep", "configs/coles930.yaml", "--times", "10", "--directions", "up", "--radii", "12",
            "--motion", "full"]
    local = runner.invoke(app, [*args, "--jobs", "1", "--out", str(tmp_path / "a")])
    assert local.exit_code == 0, local.output
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        monkeypatch.setenv("FLEXCRANE_SCHEDULER", cluster.scheduler_address)
        res = runner.invoke(app, [*args, "--out", str(tmp_path / "b")])
    assert res.exit_code == 0, res.output
    assert _csvs(tmp_path / "a") == _csvs(tmp_path / "b")
    steps = lambda out: [ln.split(" done")[0] for ln in out.splitlines() if ln.startswith("[")]
    assert steps(res.output) == steps(local.output) == ["[1/1] coles930: 10 s up"]


def _slow(x):
    time.sleep(x)
    return x


def test_interrupt_cancels_remaining_tasks():
    """Leaving the loop early (Ctrl-C raises out of it the same way) cancels what is left."""
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        gen = DaskExecutor(cluster.scheduler_address).run(_slow, [0.01] + [2.0] * 5)
        first = next(gen)
        gen.close()  # what a KeyboardInterrupt in the sweep's loop does to the generator
        assert first == (0, 0.01)
        t0 = time.time()
        while cluster.scheduler.tasks and time.time() - t0 < 5:
            time.sleep(0.05)
        assert not cluster.scheduler.tasks


def test_same_results_as_process_pool():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        dask = run_all(DaskExecutor(cluster.scheduler_address), abs, [-3, 2, -1])
    assert dask == run_all(ProcessExecutor(2), abs, [-3, 2, -1]) == [3, 2, 1]


def test_unreachable_scheduler_exit_1(tmp_path, monkeypatch):
    import flexcrane_cli.run.executor_dask as ed

    monkeypatch.setattr(ed, "CONNECT_TIMEOUT_S", 1)
    res = runner.invoke(app, ["sweep", "configs/coles930.yaml", *SMALL, "--scheduler",
                              "tcp://127.0.0.1:9", "--out", str(tmp_path)])
    assert res.exit_code == 1 and "dask scheduler" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "coles930" / "load_chart.csv").exists()


def test_bad_scheduler_address_exit_2(tmp_path):
    res = runner.invoke(app, ["sweep", "configs/coles930.yaml", "--scheduler", "localhost",
                              "--out", str(tmp_path)])
    assert res.exit_code == 2 and "--scheduler" in res.output
