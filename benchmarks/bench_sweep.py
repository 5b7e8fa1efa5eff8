"""Simulation counts, first-guess errors and peak memory of the load-chart sweep (docs/speed.md).

Run: python benchmarks/bench_sweep.py [--quick] [--memory]   (prints tables; not a test)

Counts of simulations and batched integrations are deterministic (the measure to compare
searches by); wall times depend on the machine's load and are printed for information only.
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time

import numpy as np

from flexcrane_cli.charts.chart import run_task, with_overrides
from flexcrane_cli.charts.plan import BuiltCrane, curve_tasks
from flexcrane_cli.config.reading import load_config, parse_config
from flexcrane_cli.model.crane import build_model
from flexcrane_cli.dynamics.simulate import settings_from_config
from flexcrane_cli.charts.tipping import first_guess_kN, rigid_tipping_loads_kN


def per_curve(cfg) -> None:
    """Each curve of the default chart: simulations, batches, and how far the rigid chart and
    the sag-corrected first guess are from the flexible chart point (%, per radius)."""
    model = build_model(cfg)
    radii = np.array(cfg.chart.radii_m, float)
    theta = model.geometry.theta_at_radius(radii)
    total = 0
    for task in curve_tasks(BuiltCrane(cfg, model), "full"):
        t0 = time.perf_counter()
        res = run_task(task)
        wall = time.perf_counter() - t0
        total += res["n_simulations"]
        chart = np.array([r["tipping_load_kN"] for r in res["rows"]])
        st = settings_from_config(cfg, motion_time_s=task.motion_time_s, direction=task.direction)
        rigid = rigid_tipping_loads_kN(model, st, radii)
        first = first_guess_kN(model, rigid, theta)
        e_rigid = 100 * (rigid / chart - 1)
        e_first = 100 * (first / chart - 1)
        print(f"  {task.label:<10} {res['n_simulations']:4d} simulations in {res['n_batches']:2d} "
              f"batches ({wall:5.1f} s); guess error %, rigid: max |e| {np.abs(e_rigid).max():5.1f}, "
              f"sag-corrected: {np.abs(e_first).max():5.1f}")
        print("     rigid  " + " ".join(f"{e:6.1f}" for e in e_rigid))
        print("     first  " + " ".join(f"{e:6.1f}" for e in e_first))
    print(f"  chart: {total} simulations (with the validity runs)")


def one_curve(cfg, radii, label):
    task = curve_tasks(BuiltCrane.build(with_overrides(cfg, times_s=[10.0], directions=["up"],
                                                      radii_m=radii)), "full")[0]
    t0 = time.perf_counter()
    res = run_task(task)
    print(f"  {label:<28} {time.perf_counter() - t0:7.1f} s  {res['n_simulations']:5d} simulations "
          f"in {res['n_batches']:3d} batches")


def peak_rss_MB(args) -> float:
    """Peak resident memory (MB) of ``crane-chart`` with ``args`` and its worker processes."""
    probe = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True, "
             "stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL); "
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    out = subprocess.run([sys.executable, "-c", probe, "crane-chart", *args], check=True,
                         capture_output=True, text=True).stdout
    return int(out.split()[-1]) / 1024.0  # Linux: kB


def memory(cfg) -> None:
    print("peak RSS of the default sweep (COLES 930, 4 curves) against the number of radii:")
    for n in (14, 56):
        radii = ",".join(f"{r:.4g}" for r in np.linspace(4.0, 17.0, n))
        with tempfile.TemporaryDirectory() as out:
            print(f"  {n:3d} radii: {peak_rss_MB(['sweep', '--radii', radii, '--out', out]):6.0f} MB")


def main() -> None:
    quick = "--quick" in sys.argv
    cfg = load_config(None)
    if "--memory" in sys.argv:
        memory(cfg)
        return
    print("default chart, per curve (14 radii, 0.1 kN):")
    per_curve(cfg)
    print("one curve (T = 10 s up), growth with the number of radii:")
    for n in ((4, 14) if quick else (4, 7, 14, 27, 56)):
        one_curve(cfg, list(np.linspace(4.0, 17.0, n)), f"{n} radii")
    if not quick:
        print("growth with the number of boom elements (14 radii):")
        for k in (1, 2, 4):
            data = cfg.model_dump(mode="json")
            data["boom"]["elements_per_segment"] = [2 * k, 2 * k, 8 * k]
            one_curve(parse_config(data), cfg.chart.radii_m, f"{12 * k} elements")
        memory(cfg)


if __name__ == "__main__":
    main()
