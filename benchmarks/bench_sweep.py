"""Wall time and simulation counts of the load-chart sweep; scaling with radii and elements.

Run: python benchmarks/bench_sweep.py [--quick]   (prints tables; not a test)
"""
from __future__ import annotations

import sys
import tempfile
import time

import numpy as np

from flexcrane_cli.chart import chart_tasks, run_task, with_overrides
from flexcrane_cli.config import load_config, parse_config
from flexcrane_cli.sweep import run_sweep


def default_sweep() -> None:
    with tempfile.TemporaryDirectory() as out:
        lines = []
        t0 = time.perf_counter()
        code = run_sweep([None], out=out, quiet=False, echo=lines.append, err=lines.append)
        wall = time.perf_counter() - t0
    for ln in lines:
        if ln.startswith("[") or "simulations" in ln:
            print("  " + ln)
    print(f"default sweep (COLES 930, T = 30 and 10 s, up and down, 14 radii, 0.1 kN, all cores): "
          f"{wall:.1f} s, exit {code}")


def one_curve(cfg, radii, label):
    task = chart_tasks(with_overrides(cfg, times_s=[10.0], directions=["up"], radii_m=radii))[0]
    t0 = time.perf_counter()
    res = run_task(task)
    print(f"  {label:<28} {time.perf_counter() - t0:7.1f} s  {res['n_simulations']:5d} simulations "
          f"in {res['n_batches']:3d} batches")


def main() -> None:
    quick = "--quick" in sys.argv
    cfg = load_config(None)
    print("one curve (T = 10 s up), growth with the number of radii:")
    for n in ((4, 14) if quick else (4, 7, 14, 27)):
        one_curve(cfg, list(np.linspace(4.0, 17.0, n)), f"{n} radii")
    print("growth with the number of boom elements (14 radii):")
    for k in ((1, 2) if quick else (1, 2, 4)):
        data = cfg.model_dump(mode="json")
        data["boom"]["elements_per_segment"] = [2 * k, 2 * k, 8 * k]
        one_curve(parse_config(data), cfg.chart.radii_m, f"{12 * k} elements")
    if not quick:
        default_sweep()


if __name__ == "__main__":
    main()
