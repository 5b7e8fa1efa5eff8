"""Every chart radius and motion time of the shipped charts, re-simulated (issue 16; the test
tests/test_covered_motions.py does a sample of radii). Not a test.

Run: python benchmarks/check_shipped_charts.py [charts/coles930 charts/demo_rear_pull ...]

Per chart folder and radius R: a fresh run (the settings of ``crane-chart simulate``) of every
covered motion definition at every motion time (and both directions of the full-range motion)
with the published rated load (rated_chart.csv, envelope_kN) must keep F_A > 0 over the part
of the run the chart covers (θ ≥ θ_R: the whole run of an operator motion); at 1.01 x the
published envelope tipping load the governing motion must tip. Prints the lowest F_A per
radius and a summary line per chart.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

from flexcrane_cli.api import load_crane, run_settings
from flexcrane_cli.charts.chart import curve_name
from flexcrane_cli.charts.coverage import definition_labels
from flexcrane_cli.dynamics.motion import MOTION_DIRECTION
from flexcrane_cli.dynamics.simulate import simulate_rows

ROOT = Path(__file__).resolve().parents[1]


def lowest_F_A_kN(crane, runs, load_kN, radius_m):
    rows = [run_settings(crane, T, load_kN, d, motion=m, radius_m=None if m == "full" else radius_m)
            for m, T, d in runs]
    th_R = float(crane.model.geometry.theta_at_radius(radius_m)) - 1e-9
    return [float(FA[th >= th_R].min()) / 1e3
            for _, th, FA in simulate_rows(crane.model, rows, jack_only=True)]


def check(folder: Path) -> bool:
    man = json.loads((folder / "manifest.json").read_text())
    chart = pd.read_csv(folder / "load_chart.csv", keep_default_na=False, na_values=[""])
    rated = pd.read_csv(folder / "rated_chart.csv", comment="#").set_index("radius_m")
    crane = load_crane(ROOT / man["config"])
    labels = definition_labels(crane.cfg)
    s = man["settings"]
    runs = [(m, float(T), d) for m in s["motion_definitions"] for T in s["motion_times_s"]
            for d in (s["directions"] if m == "full" else [MOTION_DIRECTION[m]])]
    env = chart[chart.curve == "envelope"].set_index("radius_m")
    ok, n = True, 0
    print(f"{folder}: {len(runs)} motions per radius ({man['settings']['envelope_covers']})")
    for r in rated.index:
        low = lowest_F_A_kN(crane, runs, float(rated.envelope_kN[r]), r)
        n += len(low)
        k = min(range(len(runs)), key=lambda i: low[i])
        gov = next(x for x in runs if curve_name(pd.Series(dict(
            curve="dynamic", motion=x[0], motion_time_s=x[1], direction=x[2])), labels)
            == env.governing_curve[r])
        tip = lowest_F_A_kN(crane, [gov], 1.01 * float(env.tipping_load_kN[r]), r)[0]
        good = min(low) > 0 and tip <= 0
        ok &= good
        print(f"  R = {r:4g} m  rated {rated.envelope_kN[r]:6.1f} kN: lowest F_A {min(low):7.1f} kN "
              f"({runs[k][0]} {runs[k][1]:g} s {runs[k][2]}); 1.01 x tipping "
              f"{1.01 * env.tipping_load_kN[r]:6.1f} kN, governing motion: F_A {tip:7.2f} kN"
              f"{'' if good else '  FAILED'}")
    print(f"  {n} runs at the rated load: {'all F_A > 0' if ok else 'FAILED'}; every 1.01 x tipping "
          f"run of the governing motion {'tips' if ok else 'see above'}")
    return ok


if __name__ == "__main__":
    folders = [Path(a) for a in sys.argv[1:]] or [ROOT / "charts" / "coles930",
                                                   ROOT / "charts" / "demo_rear_pull"]
    sys.exit(0 if all([check(f) for f in folders]) else 1)
