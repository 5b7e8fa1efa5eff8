"""Whole-process start-up time of the light commands (docs/speed.md, Start-up).

Each command runs as a fresh ``python`` process, N times; the table gives the minimum wall
time and the minimum CPU time (user + system) of the process: other work on the machine only
ever adds time, and on a busy machine the CPU time is the steadier measure (on an idle one the
two agree: start-up is single-threaded). With ``--baseline REV`` the same commands
also run from the sources of git revision REV (extracted with ``git archive`` into a temporary
folder), interleaved with the current sources, so that before and after are measured under the
same load. Both trees are copied to a temporary folder without their ``__pycache__``: with
PYTHONDONTWRITEBYTECODE set, every run compiles the package from source (as an editable install
in such an environment does); otherwise the warm-up runs cache the bytecode (as ``pip install .``
does at install time).

``--floors`` times, instead, processes that only import the libraries a command needs (and,
for the compiled engine, load one trivial function from numba's cache): the whole-process
time no version of the package can go below with these libraries (docs/speed.md, round 3).

``--phases`` prints where one ``simulate --time 10 --no-plots`` spends its time, phase by
phase in one fresh process (the libraries first, then the package's own steps).

Run: python benchmarks/bench_startup.py [--repeats 20] [--baseline main] [--floors | --phases]
(not a test)
"""
from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: what the ``crane-chart`` console script runs (pyproject.toml, [project.scripts]:
#: ``cli.console_main``; ``cli.app`` in revisions before it); run with ``python -P`` so that
#: the package comes from PYTHONPATH, not from the current folder
LAUNCHER = ("import sys; from flexcrane_cli import cli; sys.argv[0] = 'crane-chart'; "
            "sys.exit(getattr(cli, 'console_main', cli.app)())")

COMMANDS = (
    ("--help",),
    ("--version",),
    ("schema",),
    ("validate", "configs/coles930.yaml"),
    ("simulate", "--help"),
    ("sweep", "--help"),
    ("validate", "--help"),
)

TARGET_S = 0.3


def run_once(source_root: Path, args: tuple[str, ...]) -> tuple[float, float]:
    """(wall, CPU) times in s of one ``crane-chart ARGS`` process importing the package from
    ``source_root``; raises if the command fails."""
    env = dict(os.environ, PYTHONPATH=str(source_root))
    cpu0 = _children_cpu_s()
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-P", "-c", LAUNCHER, *args], cwd=ROOT, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    elapsed = time.perf_counter() - t0
    cpu = _children_cpu_s() - cpu0
    if proc.returncode != 0:
        raise SystemExit(f"crane-chart {' '.join(args)} failed ({proc.returncode}): "
                         f"{proc.stderr.strip()[-300:]}")
    return elapsed, cpu


def _children_cpu_s() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def copy_worktree(into: Path) -> Path:
    """The package sources of the working tree in ``into``, without bytecode."""
    shutil.copytree(ROOT / "flexcrane_cli", into / "flexcrane_cli",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return into


def extract_revision(rev: str, into: Path) -> Path:
    """The package sources of git revision ``rev`` in ``into`` (read-only use of the repo)."""
    into.mkdir()
    archive = into / "src.tar"
    with open(archive, "wb") as f:
        subprocess.run(["git", "-C", str(ROOT), "archive", rev, "flexcrane_cli"], stdout=f,
                       check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    return into


#: the libraries each light or single-run command imports whatever the package does (typer for
#: the command line, pydantic's BaseModel and PyYAML for the config, numpy; numba for the compiled engine,
#: which itself imports scipy.linalg through numba.np.arraymath)
FLOORS = (
    ("python -c pass", ""),
    ("typer (--help)", "import typer"),
    ("typer, numpy, pydantic, yaml (validate)",
     "import typer, numpy, yaml; from pydantic import BaseModel"),
    ("+ scipy.linalg (the model's modes)",
     "import typer, numpy, yaml, scipy.linalg; from pydantic import BaseModel"),
    ("+ numba, one function from its cache (simulate)",
     "import typer, numpy, yaml, scipy.linalg, floor_probe; from pydantic import BaseModel; "
     "floor_probe.f(1.0)"),
)
_PROBE_MODULE = "from numba import njit\n\n\n@njit(cache=True)\ndef f(x):\n    return x + 1.0\n"


def floors(repeats: int) -> None:
    """Print :data:`FLOORS`: minimum wall and CPU time of ``repeats`` processes each."""
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "floor_probe.py").write_text(_PROBE_MODULE)
        # one BLAS thread and the console script's exit without teardown, as the commands run
        env = dict(os.environ, PYTHONPATH=tmp, NUMBA_CACHE_DIR=str(Path(tmp) / "cache"))
        env.setdefault("OPENBLAS_NUM_THREADS", "1")

        def once(code: str) -> tuple[float, float]:
            cpu0 = _children_cpu_s()
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", code + "\nimport os; os._exit(0)"], env=env,
                           check=True)
            return time.perf_counter() - t0, _children_cpu_s() - cpu0

        for _, code in FLOORS:  # warm-up: numba compiles the probe into its cache once
            once(code)
        best = {name: (float("inf"), float("inf")) for name, _ in FLOORS}
        for _ in range(repeats):
            for name, code in FLOORS:
                wall, cpu = once(code)
                best[name] = (min(best[name][0], wall), min(best[name][1], cpu))
    print(f"library floors: whole processes importing only these, minimum of {repeats} runs")
    width = max(len(name) for name, _ in FLOORS) + 2
    for name, _ in FLOORS:
        print(f"{name:<{width}}{1e3 * best[name][0]:8.0f} ms wall {1e3 * best[name][1]:6.0f} ms CPU")


#: one ``simulate --time 10 --no-plots`` in phases, in a fresh process (the best of the runs
#: is printed); the package's steps as ``cli.simulate`` takes them
_PHASES = r"""
import json, os, sys, time
T = [time.perf_counter()]
names = []
def mark(name):
    T.append(time.perf_counter()); names.append(name)
import typer, numpy, yaml
from pydantic import BaseModel
mark("typer, numpy, pydantic, yaml")
import scipy.linalg
mark("scipy.linalg")
import floor_probe
floor_probe.f(1.0)
mark("numba: import, CPU target, one cached function")
from flexcrane_cli import api
from flexcrane_cli.dynamics.simulate import simulate
from flexcrane_cli.io.csv_table import csv_text
mark("the package's modules for simulate")
crane = api.load_crane()
mark("the config read, checked; the model built (load_crane)")
settings = api.run_settings(crane, 10.0)
run = simulate(crane.model, settings)
mark("the run: the engine from numba's cache, integration, post-processing")
text = csv_text(api.Simulation(crane, run, "full", None, 0.0).history_columns)
mark("history.csv's columns and text")
print(json.dumps(dict(zip(names, [b - a for a, b in zip(T, T[1:])]))))
os._exit(0)
"""


def phases(repeats: int) -> None:
    """Print :data:`_PHASES`: for each phase the minimum over ``repeats`` processes."""
    import json

    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "floor_probe.py").write_text(_PROBE_MODULE)
        # the probe cached beside its file; the package's engine in its own cache, as a user
        # runs it (numba_cache chooses it); the first run is a warm-up
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([tmp, str(ROOT)]))
        env.pop("NUMBA_CACHE_DIR", None)
        env.setdefault("OPENBLAS_NUM_THREADS", "1")  # as the command sets it
        subprocess.run([sys.executable, "-P", "-c", _PHASES], env=env, check=True,
                       capture_output=True)
        best: dict[str, float] = {}
        for _ in range(repeats):
            out = subprocess.run([sys.executable, "-P", "-c", _PHASES], env=env, check=True,
                                 capture_output=True, text=True).stdout
            for name, sec in json.loads(out.splitlines()[-1]).items():
                best[name] = min(best.get(name, float("inf")), sec)
    print(f"simulate --time 10 --no-plots in phases, one process, minimum of {repeats} runs")
    width = max(map(len, best)) + 2
    for name, sec in best.items():
        print(f"{name:<{width}}{1e3 * sec:8.1f} ms")
    print(f"{'sum':<{width}}{1e3 * sum(best.values()):8.1f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20, help="runs per command (minimum taken)")
    ap.add_argument("--baseline", help="git revision to compare with, e.g. main")
    ap.add_argument("--floors", action="store_true", help="time the libraries alone (FLOORS)")
    ap.add_argument("--phases", action="store_true", help="one simulate in phases (_PHASES)")
    opts = ap.parse_args()
    if opts.floors:
        floors(opts.repeats)
        return
    if opts.phases:
        phases(opts.repeats)
        return
    with tempfile.TemporaryDirectory() as tmp:
        roots = {"now": copy_worktree(Path(tmp) / "now")}
        if opts.baseline:
            roots = {f"before ({opts.baseline})": extract_revision(opts.baseline,
                                                                   Path(tmp) / "before"), **roots}
        best = {(name, cmd): (float("inf"), float("inf")) for name in roots for cmd in COMMANDS}
        for name, root in roots.items():  # warm-up: byte-compile both trees
            for cmd in COMMANDS:
                run_once(root, cmd)
        for _ in range(opts.repeats):
            for cmd in COMMANDS:
                for name, root in roots.items():
                    wall, cpu = run_once(root, cmd)
                    best[name, cmd] = (min(best[name, cmd][0], wall), min(best[name, cmd][1], cpu))
    py = min(_python_only() for _ in range(opts.repeats))
    width = max(len(" ".join(c)) for c in COMMANDS) + 12
    compiled = "compiled on every run (PYTHONDONTWRITEBYTECODE)" if os.environ.get(
        "PYTHONDONTWRITEBYTECODE") else "cached bytecode"
    print(f"whole-process times, minimum of {opts.repeats} runs; package {compiled}; "
          f"python -c pass: {1e3 * py:.0f} ms; target <= {1e3 * TARGET_S:.0f} ms")
    print(f"{'':<{width}}" + "".join(f"{name + ': wall, CPU':>28}" for name in roots))
    for cmd in COMMANDS:
        row = "".join(f"{1e3 * best[name, cmd][0]:18.0f} ms {1e3 * best[name, cmd][1]:4.0f} ms"
                      for name in roots)
        print(f"{'crane-chart ' + ' '.join(cmd):<{width}}{row}")


def _python_only() -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
