"""The numbers of docs/speed.md, "Issue 22" (the targets of the speed issue), in one run.

Run: python benchmarks/bench_speed.py [--baseline REV] [--rounds N] [--counts]   (not a test)

Times whole ``crane-chart`` processes (wall and CPU of the process tree, from the operating
system's accounting of the finished children), the working tree (A) and, with ``--baseline
REV``, the committed tree of git revision REV (B, extracted with ``git archive`` into a
temporary folder: nothing is written into this checkout), in turns A B A B ... so that both
see the same load; medians over the rounds and the median of the pairwise ratios A/B:

- the default sweep ``crane-chart sweep configs/coles930.yaml`` (2 worker processes; each tree its own
  configs/coles930.yaml, also for ``--counts``);
- ``crane-chart simulate --time 30 --no-plots`` and ``--time 10 --no-plots`` (built-in COLES 930);
- ``crane-chart --help`` and ``crane-chart validate configs/coles930.yaml``;
- in process: one flexible T = 10 s ``simulate`` (build the model + run, the compiled engine
  loaded), the minimum of 5.

Then the issue's target ratios: sweep / simulate T = 30 s (target <= 4), simulate T = 10 s /
Exudyn's whole process (<= 0.25; Exudyn's 3.14 s as quoted by the issue unless ``--exudyn-s``
gives a figure measured here), in process / Exudyn's in-process 2.73 s (<= 0.02). With
``--counts`` the sweep is run once more in this process (one worker) and the simulations, rows
and right-hand-side evaluations are counted per motion kind (the compiled engine's
``solver_stats``). Timings on a shared machine move with the load: compare within one run.
"""
from __future__ import annotations

import argparse
import collections
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the issue's Exudyn figures (issue 22, measured by the issue's author on a 2-core machine)
EXUDYN_WHOLE_S, EXUDYN_IN_PROCESS_S = 3.14, 2.73


def git_tree(rev: str, dst: Path) -> Path:
    """The committed tree of git revision ``rev``, extracted into ``dst``."""
    data = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True,
                          capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(data)) as tar:
        tar.extractall(dst, filter="data")
    return dst


def _timed(code: Path, args: list[str], tmp: Path) -> tuple[float, float]:
    """Wall and CPU seconds (user + system of the whole process tree) of one command."""
    env = dict(os.environ, PYTHONPATH=str(code), MPLBACKEND="Agg")
    from bench_startup import LAUNCHER  # this folder is on sys.path (run as a script)

    t0 = time.perf_counter()
    r0 = os.times()
    subprocess.run([sys.executable, "-P", "-c", LAUNCHER, *args], env=env, cwd=tmp, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    r1 = os.times()
    return time.perf_counter() - t0, (r1.children_user - r0.children_user
                                      + r1.children_system - r0.children_system)


def commands(out: Path, code: Path = ROOT) -> dict[str, list[str]]:
    """The timed commands of one tree, with that tree's own shipped config (a change of the
    config, e.g. its solver tolerances, is part of what A and B compare)."""
    cfg = str(code / "configs/coles930.yaml")
    return {"sweep (default, 2 workers)": ["sweep", cfg, "--out", str(out / "sweep"), "--quiet",
                                           "--jobs", "2"],
            "simulate --time 30 --no-plots": ["simulate", "--time", "30", "--no-plots", "--out",
                                              str(out / "s30")],
            "simulate --time 10 --no-plots": ["simulate", "--time", "10", "--no-plots", "--out",
                                              str(out / "s10")],
            "--help": ["--help"],
            "validate": ["validate", cfg]}


def in_process_s(code: Path) -> float:
    """Minimum of 5: build the default model and run one T = 10 s flexible simulate."""
    prog = ("import time\nfrom flexcrane_cli.config.reading import load_config\n"
            "from flexcrane_cli.model.crane import build_model\n"
            "from flexcrane_cli.dynamics.simulate import settings_from_config, simulate\n"
            "cfg = load_config(None); simulate(build_model(cfg), settings_from_config(cfg, motion_time_s=10.0))\n"
            "best = 1e9\nfor _ in range(5):\n    t0 = time.perf_counter()\n"
            "    simulate(build_model(cfg), settings_from_config(cfg, motion_time_s=10.0))\n"
            "    best = min(best, time.perf_counter() - t0)\nprint(best)\n")
    env = dict(os.environ, PYTHONPATH=str(code))
    return float(subprocess.run([sys.executable, "-P", "-c", prog], env=env, check=True,
                                capture_output=True, text=True).stdout.split()[-1])


def counts(code: Path) -> None:
    """Simulations, rows and right-hand-side evaluations of the default sweep (one worker)."""
    prog = r'''
import collections, json, sys, tempfile
from pathlib import Path
from flexcrane_cli.dynamics import simulate as S
from flexcrane_cli.run.sweep import run_sweep
agg = collections.defaultdict(collections.Counter)
orig = S._integrate_compiled
def wrap(eom, x0, bp, t_out, settings, what):
    r = orig(eom, x0, bp, t_out, settings, what)
    a = agg[settings.motion_kind]
    a["integrations"] += 1; a["rows"] += len(eom.load_mass)
    for k in ("nfev", "njev", "nlu", "n_steps", "n_rejected"):
        a[k] += int(eom.solver_stats.get(k, 0))
    return r
S._integrate_compiled = wrap
out = Path(tempfile.mkdtemp())
run_sweep([Path(sys.argv[1])], out=out, jobs=1, quiet=True, echo=lambda *a: None, err=print)
man = json.loads(next(out.glob("*/manifest.json")).read_text())
print(json.dumps({"n_simulations": man["n_simulations"], "kinds": agg}))
'''
    env = dict(os.environ, PYTHONPATH=str(code), MPLBACKEND="Agg")
    res = json.loads(subprocess.run([sys.executable, "-P", "-c", prog, str(code / "configs/coles930.yaml")],
                                    env=env, check=True, capture_output=True, text=True).stdout.splitlines()[-1])
    print(f"\n{code}: manifest n_simulations = {res['n_simulations']}")
    print(f"{'motion kind':>12} {'integrations':>12} {'rows':>6} {'RHS':>10} {'Jacobians':>9} "
          f"{'LU':>8} {'steps':>8} {'rejected':>8}")
    tot = collections.Counter()
    for kind, a in sorted(res["kinds"].items()):
        tot.update(a)
        print(f"{kind:>12} {a['integrations']:12d} {a['rows']:6d} {a['nfev']:10d} {a['njev']:9d} "
              f"{a['nlu']:8d} {a['n_steps']:8d} {a['n_rejected']:8d}")
    print(f"{'total':>12} {tot['integrations']:12d} {tot['rows']:6d} {tot['nfev']:10d} "
          f"{tot['njev']:9d} {tot['nlu']:8d} {tot['n_steps']:8d} {tot['n_rejected']:8d}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--baseline", help="git revision to compare with (e.g. integ), or the folder "
                    "of another checkout (used as it is: its numba cache is kept)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--counts", action="store_true")
    ap.add_argument("--exudyn-s", type=float, default=EXUDYN_WHOLE_S,
                    help="Exudyn's whole-process time of the same T = 10 s run (default: the issue's)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        trees = {"A": ROOT}
        if args.baseline:  # a checkout's folder as it is, or a revision of this one
            trees["B"] = (Path(args.baseline) if Path(args.baseline).is_dir()
                          else git_tree(args.baseline, tmp / "baseline"))
        cmds = {k: commands(tmp, code) for k, code in trees.items()}
        for k, code in trees.items():  # warm-up: numba's cache loaded (or compiled) once
            _timed(code, cmds[k]["simulate --time 10 --no-plots"], tmp)
        times = {(k, name): [] for k in trees for name in cmds["A"]}
        for _ in range(args.rounds):
            for name in cmds["A"]:
                for k, code in trees.items():
                    times[k, name].append(_timed(code, cmds[k][name], tmp))
        inproc = {k: in_process_s(code) for k, code in trees.items()}
        print(f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, medians of {args.rounds} "
              f"(wall / CPU s); A = working tree" + (f", B = {args.baseline}" if args.baseline else ""))
        print(f"{'command':>32} {'A wall':>8} {'A cpu':>7}" + (
            f" {'B wall':>8} {'B cpu':>7} {'A/B wall':>9} {'A/B cpu':>8}" if "B" in trees else ""))
        med = {}
        for name in cmds["A"]:
            row = f"{name:>32}"
            for k in trees:
                w = statistics.median(t[0] for t in times[k, name])
                c = statistics.median(t[1] for t in times[k, name])
                med[k, name] = w
                row += f" {w:8.3f} {c:7.3f}"
            if "B" in trees:
                rw = statistics.median(a[0] / b[0] for a, b in zip(times["A", name], times["B", name]))
                rc = statistics.median(a[1] / b[1] for a, b in zip(times["A", name], times["B", name]))
                row += f" {rw:9.3f} {rc:8.3f}"
            print(row)
        print(f"{'in process T = 10 s (min of 5)':>32} {inproc['A']:8.3f}" + (
            f" {'':>7} {inproc['B']:8.3f}" if "B" in trees else ""))
        print("\ntargets (issue 22):")
        for k in trees:
            sweep = statistics.median(a[0] / b[0] for a, b in zip(times[k, "sweep (default, 2 workers)"],
                                                                  times[k, "simulate --time 30 --no-plots"]))
            print(f"  {k}: sweep / simulate T=30 (paired median) {sweep:.2f} (<= 4); simulate T=10 / "
                  f"Exudyn {med[k, 'simulate --time 10 --no-plots'] / args.exudyn_s:.3f} (<= 0.25); "
                  f"in process / Exudyn {inproc[k] / EXUDYN_IN_PROCESS_S:.4f} (<= 0.02); "
                  f"--help {med[k, '--help']:.3f} s, validate {med[k, 'validate']:.3f} s (<= 0.25)")
        if args.counts:
            for code in trees.values():
                counts(code)


if __name__ == "__main__":
    main()
