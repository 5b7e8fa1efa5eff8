"""Whole-process start-up time of the light commands (README, Speed / Start-up).

Each command runs as a fresh ``python`` process, N times; the table gives the minimum wall
time (other work on the machine only ever adds time). With ``--baseline REV`` the same commands
also run from the sources of git revision REV (extracted with ``git archive`` into a temporary
folder), interleaved with the current sources, so that before and after are measured under the
same load.

Run: python benchmarks/bench_startup.py [--repeats 20] [--baseline main]   (not a test)
"""
from __future__ import annotations

import argparse
import os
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


def run_once(source_root: Path, args: tuple[str, ...]) -> float:
    """Wall time (s) of one ``crane-chart ARGS`` process importing the package from
    ``source_root``; raises if the command fails."""
    env = dict(os.environ, PYTHONPATH=str(source_root))
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-P", "-c", LAUNCHER, *args], cwd=ROOT, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    elapsed = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"crane-chart {' '.join(args)} failed ({proc.returncode}): "
                         f"{proc.stderr.strip()[-300:]}")
    return elapsed


def extract_revision(rev: str, into: Path) -> Path:
    """The package sources of git revision ``rev`` in ``into`` (read-only use of the repo)."""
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
        roots = {"now": ROOT}
        if opts.baseline:
            roots = {f"before ({opts.baseline})": extract_revision(opts.baseline, Path(tmp)),
                     "now": ROOT}
        best = {(name, cmd): float("inf") for name in roots for cmd in COMMANDS}
        for name, root in roots.items():  # warm-up: byte-compile both trees
            for cmd in COMMANDS:
                run_once(root, cmd)
        for _ in range(opts.repeats):
            for cmd in COMMANDS:
                for name, root in roots.items():
                    best[name, cmd] = min(best[name, cmd], run_once(root, cmd))
    py = min(_python_only() for _ in range(opts.repeats))
    width = max(len(" ".join(c)) for c in COMMANDS) + 12
    print(f"whole-process wall time, minimum of {opts.repeats} runs (python -c pass: "
          f"{1e3 * py:.0f} ms); target <= {1e3 * TARGET_S:.0f} ms")
    print(f"{'command':<{width}}" + "".join(f"{name:>22}" for name in roots))
    for cmd in COMMANDS:
        row = "".join(f"{1e3 * best[name, cmd]:19.0f} ms" for name in roots)
        print(f"{'crane-chart ' + ' '.join(cmd):<{width}}{row}")


def _python_only() -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    return time.perf_counter() - t0


if __name__ == "__main__":
    main()
