"""In process: a fresh build of the default COLES 930 + one flexible T = 10 s ``simulate``, and
its pieces, for the working tree (A) and a baseline revision (B), in one run (docs/speed.md,
"Issue 22, round 2: in process").

Run: python benchmarks/bench_inprocess.py [--baseline REV] [--rounds N] [--repeats N]
                                          [--blas-threads K]      (prints a table; not a test)

Each round runs one worker process per tree, in turns A B A B ... (both see the same load);
a worker loads the compiled engine (one warm-up run), then times every piece ``--repeats``
times and keeps the minimum, of the wall time and of the process's CPU time (less moved by
other jobs; with several BLAS threads it counts them all). The table gives the minimum over
the rounds and the ratios A/B.
``--blas-threads K`` sets OPENBLAS_NUM_THREADS=K in the workers (the small matrix products of
the post-processing pay OpenBLAS's thread start-up on a loaded 2-core machine; the command
line sets 1 for its light commands, docs/speed.md, Start-up). B is extracted with
``git archive`` into a temporary folder: nothing is written into this checkout.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the issue's Exudyn figure (issue 22: in process, measured by the issue's author, 2 cores)
EXUDYN_IN_PROCESS_S = 2.73

PIECES = ("build + simulate T = 10 s (fresh model)", "build_model", "  section properties (cloud)",
          "  assemble (M, K, mass cloud)", "simulate, fresh model", "  axial_force_parts (3 K_G)",
          "  _second_order_operator", "simulate, model reused (per run)",
          "  buckling_ratio_history (1001 steps)")


def worker(repeats: int) -> dict[str, float]:
    """The pieces' minimum wall and CPU times (s) in this process: keys "wall <piece>" and
    "cpu <piece>" (CPU: this process's user + system time, all its threads)."""
    import numpy as np

    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.dynamics import modal
    from flexcrane_cli.dynamics.equations import _second_order_operator
    from flexcrane_cli.dynamics.simulate import settings_from_config, simulate
    from flexcrane_cli.model.beam import BoomSpec, assemble
    from flexcrane_cli.model.crane import build_model

    cfg = load_config(None)
    st = settings_from_config(cfg, motion_time_s=10.0)
    res = simulate(build_model(cfg), st)  # numba: load the compiled engine
    th, thd = res.theta, np.gradient(res.theta, res.t)
    axial = np.linspace(-3e5, -2e5, len(th))
    spec = BoomSpec.from_config(cfg)
    best: dict[str, float] = {f"{c} {k}": float("inf") for k in PIECES for c in ("wall", "cpu")}

    def keep(key, wall, cpu):
        best[f"wall {key}"] = min(best[f"wall {key}"], wall)
        best[f"cpu {key}"] = min(best[f"cpu {key}"], cpu)

    def timed(key, fn):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        keep(key, time.perf_counter() - t0, time.process_time() - c0)
        return out

    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        model = timed("build_model", lambda: build_model(cfg))
        timed("simulate, fresh model", lambda: simulate(model, st))
        keep(PIECES[0], time.perf_counter() - t0, time.process_time() - c0)
        timed("simulate, model reused (per run)", lambda: simulate(model, st))
        fe = timed("  assemble (M, K, mass cloud)", lambda: assemble(spec))
        timed("  section properties (cloud)", lambda: spec.section_at(fe.cloud_s))
        timed("  axial_force_parts (3 K_G)", lambda: modal.axial_force_parts(fe))
        timed("  _second_order_operator",
              lambda: _second_order_operator(model.boom, model.geometry.tip_station))
        timed("  buckling_ratio_history (1001 steps)",
              lambda: modal.buckling_ratio_history(model, th, thd, axial))
    return best


def _run(code: Path, repeats: int, blas_threads: int | None) -> dict[str, float]:
    env = dict(os.environ, PYTHONPATH=str(code), MPLBACKEND="Agg")
    if blas_threads:
        env["OPENBLAS_NUM_THREADS"] = str(blas_threads)
    out = subprocess.run([sys.executable, "-P", __file__, "--worker", str(repeats)], env=env,
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", default="e3dc56b", help="git revision of B (default e3dc56b)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--blas-threads", type=int, default=None)
    ap.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker is not None:
        print(json.dumps(worker(args.worker)))
        return
    with tempfile.TemporaryDirectory() as tmp:
        from bench_speed import git_tree  # this folder is on sys.path (run as a script)

        base = git_tree(args.baseline, Path(tmp))
        runs = {"A": [], "B": []}
        for _ in range(args.rounds):
            runs["A"].append(_run(ROOT, args.repeats, args.blas_threads))
            runs["B"].append(_run(base, args.repeats, args.blas_threads))
    best = {k: {p: min(r[p] for r in v) for p in runs["A"][0]} for k, v in runs.items()}
    print(f"load average {os.getloadavg()[0]:.2f}; OPENBLAS_NUM_THREADS="
          f"{args.blas_threads or os.environ.get('OPENBLAS_NUM_THREADS', 'default')}; "
          f"min of {args.repeats} x {args.rounds} rounds")
    print(f"| piece | before (B = {args.baseline}): CPU / wall [ms] | after (A): CPU / wall [ms] "
          f"| after / before: CPU / wall |")
    print("|---|---|---|---|")
    for p in PIECES:
        name = "&nbsp;&nbsp;" + p.strip() if p.startswith("  ") else p
        cells = [f"{1e3 * best[k]['cpu ' + p]:.1f} / {1e3 * best[k]['wall ' + p]:.1f}" for k in "BA"]
        ratio = (f"{best['A']['cpu ' + p] / best['B']['cpu ' + p]:.2f} / "
                 f"{best['A']['wall ' + p] / best['B']['wall ' + p]:.2f}")
        print(f"| {name} | {cells[0]} | {cells[1]} | {ratio} |")
    for k, label in (("A", "after"), ("B", "before")):
        print(f"in process / Exudyn's {EXUDYN_IN_PROCESS_S} s, {label}: CPU "
              f"{best[k]['cpu ' + PIECES[0]] / EXUDYN_IN_PROCESS_S:.4f}, wall "
              f"{best[k]['wall ' + PIECES[0]] / EXUDYN_IN_PROCESS_S:.4f} (target <= 0.02)")


if __name__ == "__main__":
    main()
