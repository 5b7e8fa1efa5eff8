"""Convergence of the whole default chart in the solver settings (docs/numerics.md).

Every dynamic chart point of every curve of the default chart (``charts.plan.curve_tasks``:
the paper's full-range motion 30 s / 10 s up and down, and the operator motions from_radius,
to_radius and lmi_stop at 30 s and 10 s; flexible second-order boom, all chart radii) is
computed with a fine search (bracket 0.01 kN, its midpoint taken as the root) for solver
settings from a tight reference (rtol 1e-7, atol 1e-9, output step 0.005 s) to loose ones.
Printed per setting: the largest change against the reference per curve family (full range,
operator motions) and where, how much worse than the default setting it is at its worst point
(change of the setting − change of the default, same point), and the work: simulations,
right-hand sides, Jacobians, LU factorisations, steps (the engines' ``solver_stats``), CPU and
wall seconds of the setting's searches (in this one process). The midpoint of a 0.01 kN
bracket resolves a root to about ±0.005 kN: smaller differences are the search's, not the
solver's. The bounds of ``config/values.py`` (NUMERICAL_BOUNDS) are settings this study verified.

Run: nice python benchmarks/convergence_solver.py [--quick] [--config FILE] [--json OUT]
(FILE: a crane or a family file, every member studied in turn)
(not a test: the full study of COLES 930 takes ~5 min of CPU on one core; --quick: the 10 s
curves, the reference and issue 22's four settings).
"""
from __future__ import annotations

import argparse
import collections
import json
import time

import numpy as np

from flexcrane_cli.charts.operator_curves import operator_tipping_loads
from flexcrane_cli.charts.plan import BuiltCrane, curve_tasks
from flexcrane_cli.charts.tipping import (dynamic_tipping_loads, first_guess_kN,
                                          rigid_tipping_loads_kN)
from flexcrane_cli.config.family import load_any
from flexcrane_cli.dynamics import simulate as S
from flexcrane_cli.dynamics.simulate import settings_from_config

REFERENCE = dict(rtol=1e-7, atol=1e-9, output_step_s=0.005)
SETTINGS = {
    "reference": REFERENCE,
    # issue 22's candidates
    "default (rtol 1e-5, atol 1e-7)": dict(rtol=1e-5, atol=1e-7, output_step_s=0.01),
    "rtol 1e-4 (atol 1e-7)": dict(rtol=1e-4, atol=1e-7, output_step_s=0.01),
    "rtol 1e-4, atol 1e-6": dict(rtol=1e-4, atol=1e-6, output_step_s=0.01),
    "rtol 1e-3 (atol 1e-7)": dict(rtol=1e-3, atol=1e-7, output_step_s=0.01),
    # the sampling alone: the reference's tolerances at the chart's output step
    "reference tolerances, step 0.01 s": dict(rtol=1e-7, atol=1e-9, output_step_s=0.01),
    # the bounds of config/values.py (NUMERICAL_BOUNDS) and beyond them
    "rtol 1e-6": dict(rtol=1e-6, atol=1e-7, output_step_s=0.01),
    "atol 1e-6": dict(rtol=1e-5, atol=1e-6, output_step_s=0.01),
    "atol 1e-5": dict(rtol=1e-5, atol=1e-5, output_step_s=0.01),
    "atol 1e-4": dict(rtol=1e-5, atol=1e-4, output_step_s=0.01),
    "step 0.02 s": dict(rtol=1e-5, atol=1e-7, output_step_s=0.02),
    "bounds' corner rtol 1e-3, atol 1e-4, step 0.02 s": dict(rtol=1e-3, atol=1e-4,
                                                            output_step_s=0.02),
    "rtol 1e-2 (refused)": dict(rtol=1e-2, atol=1e-7, output_step_s=0.01),
}
#: --quick: the reference and issue 22's candidates
QUICK_SETTINGS = ("reference", "default (rtol 1e-5, atol 1e-7)", "rtol 1e-4 (atol 1e-7)",
                  "rtol 1e-4, atol 1e-6", "rtol 1e-3 (atol 1e-7)")
DEFAULT = "default (rtol 1e-5, atol 1e-7)"
SEARCH_TOLERANCE_KN = 0.01
STATS = ("nfev", "njev", "nlu", "n_steps", "n_rejected")


class WorkCounter:
    """Simulations (rows) and the engines' solver_stats of every integration, while active."""

    def __init__(self):
        self.counts = collections.Counter()
        self._orig = S._integrate

    def __enter__(self):
        def counted(eom, x0, bp, t_out, settings, what):
            out = self._orig(eom, x0, bp, t_out, settings, what)
            self.counts["simulations"] += len(eom.load_mass)
            self.counts["integrations"] += 1
            for k in STATS:
                self.counts[k] += int(eom.solver_stats.get(k, 0))
            return out
        S._integrate = counted
        return self

    def __exit__(self, *exc):
        S._integrate = self._orig


def curve_key(task) -> str:
    return f"{task.motion_time_s:g} s {task.direction if task.motion == 'full' else task.motion}"


def chart_points(crane, task, solver) -> np.ndarray:
    """Midpoints (kN) of the fine brackets of one curve at every radius."""
    cfg, model, ch = crane.cfg, crane.run_model, crane.cfg.chart
    radii = np.asarray(task.radii_m, float)
    if task.motion == "full":
        st = settings_from_config(cfg, motion_time_s=task.motion_time_s,
                                  direction=task.direction, ramp_s=task.ramp_s, **solver)
        guess = rigid_tipping_loads_kN(model, st, radii)
        guess = first_guess_kN(model, guess, model.geometry.theta_at_radius(radii),
                               crane.sag_ratio(radii))
        pts = dynamic_tipping_loads(model, st, radii, SEARCH_TOLERANCE_KN, guess,
                                    tuple(ch.scan_factors_of_rigid), ch.fragility_fraction_of_load)
    else:
        _, pts = operator_tipping_loads(model, cfg, task.motion, task.motion_time_s, radii,
                                        SEARCH_TOLERANCE_KN, task.ramp_s,
                                        sag_ratio=crane.sag_ratio(radii), **solver)
    return np.array([0.5 * (p.lo_kN + p.hi_kN) for p in pts])


def run_setting(crane, tasks, solver) -> dict:
    t0, c0 = time.perf_counter(), time.process_time()
    with WorkCounter() as wc:
        points = {curve_key(t): chart_points(crane, t, solver).tolist() for t in tasks}
    return dict(points=points, work=dict(wc.counts), cpu_s=time.process_time() - c0,
                wall_s=time.perf_counter() - t0)


def family(key: str) -> str:
    return "full range" if key.split()[-1] in ("up", "down") else "operator"


def report(res: dict, radii) -> None:
    ref = res["reference"]["points"]
    dflt = res[DEFAULT]["points"]
    print(f"\nlargest change of a chart point against the reference (radii {radii[0]:g}-"
          f"{radii[-1]:g} m), kN, and where; 'vs default': largest (|change| - |default's "
          "change|) over all points")
    fams = sorted({family(k) for k in ref})
    print(f"{'setting':32s} " + " ".join(f"{f + ' [kN, where]':>30s}" for f in fams)
          + f" {'vs default':>10s} {'sims':>6s} {'RHS':>9s} {'Jac':>6s} {'LU':>7s} "
            f"{'steps':>8s} {'CPU s':>7s}")
    for name, r in res.items():
        if name == "reference":
            continue
        cells = []
        for f in fams:
            best = (-1.0, "")
            for k in ref:
                if family(k) != f:
                    continue
                d = np.abs(np.array(r["points"][k]) - ref[k])
                i = int(np.argmax(d))
                best = max(best, (float(d[i]), f"{k}, {radii[i]:g} m"))
            cells.append(f"{best[0]:7.3f} ({best[1]})")
        worse = max(float(np.max(np.abs(np.array(r["points"][k]) - ref[k])
                                 - np.abs(np.array(dflt[k]) - ref[k]))) for k in ref)
        w = r["work"]
        print(f"{name:32s} " + " ".join(f"{c:>30s}" for c in cells)
              + f" {worse:10.3f} {w['simulations']:6d} {w['nfev']:9d} {w['njev']:6d} "
                f"{w['nlu']:7d} {w['n_steps']:8d} {r['cpu_s']:7.1f}")
    print("\nper curve, largest change (kN):")
    for name, r in res.items():
        if name != "reference":
            print(f"  {name:32s} " + ", ".join(
                f"{k}: {np.max(np.abs(np.array(r['points'][k]) - ref[k])):.3f}" for k in ref))
    w = res["reference"]["work"]
    print(f"reference: {w['simulations']} simulations, {w['nfev']} RHS, "
          f"{res['reference']['cpu_s']:.1f} s CPU")


def study(name: str, cfg, quick: bool) -> dict:
    """Every setting on every curve of one crane's default chart; the results by setting."""
    crane = BuiltCrane.build(cfg)
    tasks = [t for t in curve_tasks(crane) if not quick or t.motion_time_s == 10.0]
    print(f"\n{name}: {len(tasks)} curves x {len(cfg.chart.radii_m)} radii: "
          + ", ".join(curve_key(t) for t in tasks), flush=True)
    S.simulate(crane.run_model, settings_from_config(cfg, motion_time_s=10.0))  # engine loaded
    res = {}
    for label, solver in SETTINGS.items():
        if quick and label not in QUICK_SETTINGS:
            continue
        try:
            res[label] = run_setting(crane, tasks, solver)
        except Exception as exc:  # a setting beyond the bounds may fail: say so, go on
            print(f"  {label:32s} failed: {type(exc).__name__}: {exc}", flush=True)
            continue
        w = res[label]["work"]
        print(f"  {label:32s} done: {w['simulations']} simulations, {w['nfev']} RHS, "
              f"{res[label]['cpu_s']:.0f} s CPU", flush=True)
    report(res, list(cfg.chart.radii_m))
    criterion(res, float(cfg.chart.tolerance_kN))
    return dict(radii_m=list(cfg.chart.radii_m), tolerance_kN=float(cfg.chart.tolerance_kN),
                results=res)


def criterion(res: dict, tolerance_kN: float) -> None:
    """Issue 22's rule, stated before the study: a setting may replace the default if on every
    chart point its change against the reference is <= 0.25 x chart.tolerance_kN and at most
    0.01 kN more than the default's change (the chart's self-check is the sweep's)."""
    ref, dflt = res["reference"]["points"], res[DEFAULT]["points"]
    print(f"criterion: change <= {0.25 * tolerance_kN:g} kN (0.25 x chart.tolerance_kN) and <= "
          "the default's + 0.01 kN on every point:")
    for label in QUICK_SETTINGS[2:]:
        if label not in res:
            continue
        pts = res[label]["points"]
        worst = max(float(np.max(np.abs(np.array(pts[k]) - ref[k]))) for k in ref)
        worse = max(float(np.max(np.abs(np.array(pts[k]) - ref[k]) - np.abs(np.array(dflt[k])
                                                                            - ref[k]))) for k in ref)
        ok = worst <= 0.25 * tolerance_kN and worse <= 0.01
        print(f"  {label:32s} largest change {worst:.3f} kN, worse than the default by "
              f"{worse:.3f} kN: {'met' if ok else 'NOT met'}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="the 10 s curves only, the reference and issue 22's four settings")
    ap.add_argument("--config", default="configs/coles930.yaml",
                    help="a crane or a family file (every member is studied)")
    ap.add_argument("--json", help="write the chart points and work of every setting here")
    args = ap.parse_args()
    out = {}
    for name, cfg in load_any(args.config):
        out[name] = study(name, cfg, args.quick)
        if args.json:
            with open(args.json, "w") as f:
                json.dump(dict(config=args.config, quick=args.quick, settings=SETTINGS,
                               cranes=out), f, indent=1)


if __name__ == "__main__":
    main()
