"""The Python front door (docs/api.md) and the sweep's one way through (docs/architecture.md).

The documented examples are regression tests: every ```python block of every page in docs/
runs here, page by page in one namespace, from the repository root."""
from __future__ import annotations

import os
import pickle
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import flexcrane_cli as fc

REPO = Path(__file__).resolve().parents[1]
DOC_PAGES = sorted((REPO / "docs").glob("*.md"))
_BLOCK = re.compile(r"^```python\n(.*?)^```", re.M | re.S)


def python_blocks(page: Path) -> list[str]:
    return _BLOCK.findall(page.read_text())


@pytest.mark.parametrize("page", [p for p in DOC_PAGES if python_blocks(p)], ids=lambda p: p.name)
def test_documented_examples_run(page, monkeypatch):
    monkeypatch.chdir(REPO)
    namespace: dict = {}
    for k, block in enumerate(python_blocks(page)):
        try:
            exec(compile(block, f"{page.name}[python block {k + 1}]", "exec"), namespace)
        except Exception as exc:  # name the block that failed
            raise AssertionError(f"{page.name}, python block {k + 1}: {type(exc).__name__}: {exc}") from exc


def test_api_page_has_examples():
    assert len(python_blocks(REPO / "docs" / "api.md")) >= 5


def test_front_door_names():
    assert {"load_crane", "Crane", "ConfigError", "SimulationError"} <= set(fc.__all__)
    with pytest.raises(AttributeError):
        fc.no_such_name  # noqa: B018


def test_bad_argument_names_the_argument():
    crane = fc.load_crane()
    with pytest.raises(fc.ConfigError) as exc:
        crane.simulate(time_s=10, load_kN=-3)
    assert exc.value.problems == ["load_kN: -3: the hook load must be a positive number of kN"]
    with pytest.raises(fc.ConfigError, match="radius_m"):
        crane.simulate(time_s=10, motion="to_radius")


def test_load_crane_refuses_a_crane_that_tips_unloaded(tmp_path):
    text = (REPO / "configs" / "coles930.yaml").read_text()
    bad = tmp_path / "light.yaml"
    bad.write_text(text.replace("weight_N: 200000.0", "weight_N: 20000.0"))
    with pytest.raises(fc.ConfigError, match="chassis.weight_N"):
        fc.load_crane(bad)


def test_api_simulation_is_the_cli_simulation(tmp_path):
    """The CLI writes what the front door computes (same settings, same table)."""
    import pandas as pd
    from typer.testing import CliRunner

    from flexcrane_cli.cli import app

    res = CliRunner().invoke(app, ["simulate", "--time", "10", "--load", "40", "--no-plots",
                                   "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    written = pd.read_csv(tmp_path / "history.csv")
    mine = fc.load_crane().simulate(time_s=10, load_kN=40).to_dataframe()
    assert list(written.columns) == list(mine.columns)
    np.testing.assert_allclose(written.F_A_N, mine.F_A_N, rtol=1e-9, atol=1e-6)


def test_sweep_builds_each_crane_model_once(tmp_path, monkeypatch):
    """One sweep of two cranes assembles two boom FE models (:func:`model.crane.build_model`),
    whatever the number of curves: the planned tasks carry the built model."""
    import flexcrane_cli.model.crane as crane_mod
    from flexcrane_cli.run.sweep import run_sweep

    calls = []
    real = crane_mod.assemble
    monkeypatch.setattr(crane_mod, "assemble", lambda spec: calls.append(spec) or real(spec))
    code = run_sweep([REPO / "configs/coles930.yaml", REPO / "configs/demo_rear_pull.yaml"],
                     times=[10.0], radii=None, rigid=True, jobs=1, out=tmp_path, quiet=True,
                     echo=lambda *a: None, err=print)
    assert code == 0
    assert len(calls) == 2


def test_planned_tasks_need_no_config_file(tmp_path):
    """Workers receive the plan, not a path to re-read: a pickled task runs after its config
    file is gone."""
    from flexcrane_cli.charts.chart import with_overrides
    from flexcrane_cli.charts.curves import plan_curves, run_curve
    from flexcrane_cli.charts.plan import BuiltCrane
    from flexcrane_cli.config import load_config

    path = tmp_path / "crane.yaml"
    shutil.copy(REPO / "configs" / "coles930.yaml", path)
    cfg = with_overrides(load_config(path), times_s=[10.0], directions=["up"], radii_m=[12.0])
    (task,) = plan_curves(BuiltCrane.build(cfg, rigid=True), "full")
    blob = pickle.dumps(task)
    os.remove(path)
    res = run_curve(pickle.loads(blob))
    direct = run_curve(task)
    assert res["rows"][0]["tipping_load_kN"] == direct["rows"][0]["tipping_load_kN"] > 0
