"""Convergence of the COLES 930 chart in the numerical settings (docs/numerics.md).

Every dynamic chart point (4 curves × 14 radii, flexible second-order boom) is computed with a
fine search (bracket 0.01 kN, its midpoint taken as the root) for solver settings from a
tight reference (rtol 1e-7, atol 1e-9, output step 0.005 s) to loose ones, and the largest
change against the reference is printed per setting, in kN and relative to the load. The
bounds of ``config/values.py`` (NUMERICAL_BOUNDS) are the settings this study verified.

Run: python benchmarks/convergence_solver.py [--quick] (not a test: ~50 chart curves, a few
minutes on one core; --quick: the 10 s up curve only).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from flexcrane_cli.charts.tipping import (dynamic_tipping_loads, first_guess_kN,
                                          rigid_tipping_loads_kN)
from flexcrane_cli.config.reading import load_config
from flexcrane_cli.dynamics.simulate import settings_from_config
from flexcrane_cli.model.crane import build_model

REFERENCE = dict(rtol=1e-7, atol=1e-9, output_step_s=0.005)
SETTINGS = {
    "reference": REFERENCE,
    "default (rtol 1e-5, atol 1e-7, step 0.01 s)": dict(rtol=1e-5, atol=1e-7, output_step_s=0.01),
    "rtol 1e-6": dict(rtol=1e-6, atol=1e-7, output_step_s=0.01),
    "rtol 1e-4": dict(rtol=1e-4, atol=1e-7, output_step_s=0.01),
    "rtol 1e-3": dict(rtol=1e-3, atol=1e-7, output_step_s=0.01),
    "rtol 1e-2": dict(rtol=1e-2, atol=1e-7, output_step_s=0.01),
    "atol 1e-6": dict(rtol=1e-5, atol=1e-6, output_step_s=0.01),
    "atol 1e-5": dict(rtol=1e-5, atol=1e-5, output_step_s=0.01),
    "atol 1e-4": dict(rtol=1e-5, atol=1e-4, output_step_s=0.01),
    "step 0.02 s": dict(rtol=1e-5, atol=1e-7, output_step_s=0.02),
    "bounds' corner rtol 1e-3, atol 1e-4, step 0.02 s": dict(rtol=1e-3, atol=1e-4,
                                                            output_step_s=0.02),
    "issue 17's rtol 0.2, atol 1e-2": dict(rtol=0.2, atol=1e-2, output_step_s=0.01),
}
CURVES = [(30.0, "up"), (30.0, "down"), (10.0, "up"), (10.0, "down")]
SEARCH_TOLERANCE_KN = 0.01


def chart_points(cfg, model, T, direction, solver) -> np.ndarray:
    st = settings_from_config(cfg, motion_time_s=T, direction=direction, **solver)
    radii = np.asarray(cfg.chart.radii_m, float)
    guess = rigid_tipping_loads_kN(model, st, radii)
    guess = first_guess_kN(model, guess, model.geometry.theta_at_radius(radii))
    pts = dynamic_tipping_loads(model, st, radii, SEARCH_TOLERANCE_KN, guess)
    return np.array([0.5 * (p.lo_kN + p.hi_kN) for p in pts])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the 10 s up curve only")
    args = ap.parse_args()
    cfg = load_config("configs/coles930.yaml")
    model = build_model(cfg)
    curves = [(10.0, "up")] if args.quick else CURVES
    ref = {c: chart_points(cfg, model, *c, REFERENCE) for c in curves}
    print("largest change of a chart point against the reference (all radii "
          f"{cfg.chart.radii_m[0]:g}-{cfg.chart.radii_m[-1]:g} m), kN and relative:")
    for name, solver in SETTINGS.items():
        if name == "reference":
            continue
        t0 = time.perf_counter()
        worst = []
        for c in curves:
            w = chart_points(cfg, model, *c, solver)
            d = np.abs(w - ref[c])
            i = int(np.argmax(d))
            worst.append((d[i], d[i] / ref[c][i], c, cfg.chart.radii_m[i]))
        dk, rel, c, r = max(worst)
        per = ", ".join(f"{T:g} s {d}: {x[0]:.3f}" for x, (T, d) in zip(worst, curves))
        print(f"  {name:42s} {dk:8.3f} kN {rel:8.3%} (at {c[0]:g} s {c[1]}, {r:g} m)  [{per}]"
              f"  {time.perf_counter() - t0:.0f} s", flush=True)


if __name__ == "__main__":
    main()
