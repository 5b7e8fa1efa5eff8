"""Cost of the default chart, which covers the operator motions, against the paper's
full-range-only chart (issue 16, docs/operator_motions.md "Cost"). Not a test.

Run: python benchmarks/bench_default_sweep.py [--baseline DIR] [--rounds N] [--jobs J] [CONFIG]

Runs ``crane-chart sweep CONFIG`` (default configs/coles930.yaml) in turns, in one process tree
each, on this machine at the same time of day:

- ``full only``: this code with ``chart.covered_motions: [full]`` (the chart before issue 16);
- ``default``: this code as shipped (every definition the config covers);
- ``baseline`` (with ``--baseline DIR``): the code of another checkout (e.g. the main branch
  before the change), its default sweep. The tree is copied (``git archive``) so that its
  directory is never written to, and warmed up once (numba compiles into the copy).

Prints per run the wall time, the CPU time of the sweep and its workers, the simulation count
(manifest) and per curve the wall time (run_log.json); then the medians and the ratios. Wall
times on a shared machine move with the load: compare within one run of this script.
"""
from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parents[1]


def _cpu_children_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def sweep(code: Path, config: Path, out: Path, jobs: int, extra=()) -> dict:
    """One timed ``crane-chart sweep`` with the package of ``code``."""
    env = dict(os.environ, PYTHONPATH=str(code), MPLBACKEND="Agg")
    c0, t0 = _cpu_children_s(), time.perf_counter()
    subprocess.run([sys.executable, "-m", "flexcrane_cli.cli", "sweep", str(config), "--out", str(out),
                    "--jobs", str(jobs), "--quiet", *extra], env=env, check=True, cwd=code)
    wall, cpu = time.perf_counter() - t0, _cpu_children_s() - c0
    (folder,) = [p for p in out.iterdir() if p.is_dir()]
    man = json.loads((folder / "manifest.json").read_text())
    log = json.loads((folder / "run_log.json").read_text())
    return dict(wall_s=wall, cpu_s=cpu, n_simulations=man["n_simulations"],
                tasks={t["label"]: t["wall_s"] for t in log["tasks"]},
                counts={t["label"]: t["n_simulations"] for t in man["tasks"]})


def _copy_tree(src: Path, dst: Path) -> Path:
    """The committed tree of a checkout, copied (nothing is written into ``src``)."""
    archive = subprocess.run(["git", "-C", str(src), "archive", "HEAD"], check=True,
                             capture_output=True).stdout
    dst.mkdir(parents=True, exist_ok=True)
    subprocess.run(["tar", "-x", "-C", str(dst)], input=archive, check=True)
    return dst


def main() -> None:
    args = sys.argv[1:]
    baseline = Path(args[args.index("--baseline") + 1]) if "--baseline" in args else None
    rounds = int(args[args.index("--rounds") + 1]) if "--rounds" in args else 2
    jobs = int(args[args.index("--jobs") + 1]) if "--jobs" in args else 2
    skip = {args.index(k) + d for k in ("--baseline", "--rounds", "--jobs") if k in args for d in (0, 1)}
    rest = [a for i, a in enumerate(args) if i not in skip]
    config = Path(rest[0]).resolve() if rest else HERE / "configs" / "coles930.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        full_only = tmp / config.name
        data = yaml.safe_load(config.read_text())
        data["chart"]["covered_motions"] = ["full"]
        full_only.write_text(yaml.safe_dump(data))
        variants = {"full only": (HERE, full_only), "default": (HERE, config)}
        if baseline is not None:
            base = _copy_tree(baseline, (tmp / "baseline").resolve())
            variants = {"baseline": (base, config), **variants}
        for name, (code, cfg) in variants.items():  # warm-up: numba caches, imports
            sweep(code, cfg, Path(tempfile.mkdtemp(dir=tmp)), jobs,
                  ["--radii", "12", "--times", "10", "--directions", "up"])
        results = {k: [] for k in variants}
        for _ in range(rounds):
            for name, (code, cfg) in variants.items():
                r = sweep(code, cfg, Path(tempfile.mkdtemp(dir=tmp)), jobs)
                results[name].append(r)
                print(f"{name:>10}: {r['wall_s']:6.1f} s wall, {r['cpu_s']:6.1f} s CPU, "
                      f"{r['n_simulations']} simulations", flush=True)
    print(f"\nmedians over {rounds} rounds, crane-chart sweep {config.name} --jobs {jobs}:")
    med = {k: {m: statistics.median(r[m] for r in v) for m in ("wall_s", "cpu_s")}
           for k, v in results.items()}
    for k, v in med.items():
        print(f"  {k:>10}: {v['wall_s']:6.1f} s wall, {v['cpu_s']:6.1f} s CPU, "
              f"{results[k][0]['n_simulations']} simulations")
    for ref in [k for k in ("baseline", "full only") if k in med]:
        print(f"  default / {ref}: {med['default']['wall_s'] / med[ref]['wall_s']:.2f} (wall), "
              f"{med['default']['cpu_s'] / med[ref]['cpu_s']:.2f} (CPU)")
    print("\nper curve (last round): wall s / simulations")
    for k, v in results.items():
        print(f"  {k}: " + ", ".join(f"{lab} {w:.1f}/{v[-1]['counts'][lab]}"
                                     for lab, w in v[-1]["tasks"].items()))


if __name__ == "__main__":
    main()
