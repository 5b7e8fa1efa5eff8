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

Run: python benchmarks/bench_startup.py [--repeats 20] [--baseline main]   (not a test)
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

#: what the ``crane-chart`` console script runs (pyproject.toml, [project.scripts]); run with
#: ``python -P`` so that the package comes from PYTHONPATH, not from the current folder
LAUNCHER = "import sys; from flexcrane_cli.cli import app; sys.argv[0] = 'crane-chart'; sys.exit(app())"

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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20, help="runs per command (minimum taken)")
    ap.add_argument("--baseline", help="git revision to compare with, e.g. main")
    opts = ap.parse_args()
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
