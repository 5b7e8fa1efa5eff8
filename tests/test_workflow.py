"""The CI workflow (.github/workflows/charts.yml, docs/ci.md) runs the README's commands over every config."""
from __future__ import annotations

import glob
import shlex
from pathlib import Path

import yaml

from flexcrane_cli.config.family import sweep_inputs

REPO = Path(__file__).resolve().parents[1]
WORKFLOW = REPO / ".github" / "workflows" / "charts.yml"


def _workflow():
    data = yaml.safe_load(WORKFLOW.read_text())
    on = data.get("on", data.get(True))  # YAML 1.1 reads the key `on` as true
    steps = [s for job in data["jobs"].values() for s in job["steps"]]
    return on, steps


def _runs():
    return [s["run"].strip() for s in _workflow()[1] if "run" in s]


def _configs(args):
    return {Path(p).resolve() for a in args if a.startswith("configs/")
            for p in glob.glob(str(REPO / a))}


def test_runs_on_push_and_uploads_the_output_folder():
    on, steps = _workflow()
    assert on == "push" or "push" in on
    sweep = next(shlex.split(r) for r in _runs() if r.startswith("crane-chart sweep") and "--check" in r)
    out = sweep[sweep.index("--out") + 1]
    assert sweep[sweep.index("--check") + 1] == "charts" and out != "charts"
    upload = next(s for s in steps if "upload-artifact" in s.get("uses", ""))
    assert upload["with"]["path"].rstrip("/") == out and upload.get("if") == "always()"


def test_commands_are_the_documented_ones():
    """docs/ci.md lists the workflow's commands; the first two are the README's test command;
    .ci/run runs the README's two set-up commands in the README's order."""
    page = (REPO / "docs" / "ci.md").read_text()
    runs = _runs()
    for r in runs:
        assert r in page, f"workflow command not in docs/ci.md: {r}"
    readme_test = "pip install -e '.[test]' && pytest"
    assert readme_test in (REPO / "README.md").read_text()
    assert runs[:2] == readme_test.split(" && ")
    ci = (REPO / ".ci" / "run").read_text()
    steps = [ci.index(s) for s in ("python -m pip install .\n", "crane-chart sweep configs/coles930.yaml --out",
                                   "python -m pip install -e '.[test]'", 'python -m pytest "$@"')]
    assert steps == sorted(steps)


def test_every_config_is_validated_and_rebuilt_with_check():
    runs = [shlex.split(r) for r in _runs()]
    every = {p.resolve() for p in (REPO / "configs").glob("*.yaml")}
    validated = set().union(*[_configs(r[2:]) for r in runs if r[:2] == ["crane-chart", "validate"]])
    rebuilt = set().union(*[_configs(r[2:]) for r in runs
                            if r[:2] == ["crane-chart", "sweep"] and "--check" in r])
    assert every and validated == every and rebuilt == every


def test_every_chart_the_check_compares_is_stored():
    """--check charts needs charts/<name>/load_chart.csv for every crane and family member."""
    for inp in sweep_inputs(sorted((REPO / "configs").glob("*.yaml"))):
        assert (REPO / "charts" / inp.name / "load_chart.csv").exists(), inp.name
