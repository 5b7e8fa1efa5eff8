"""The measured numbers of docs/operator_motions.md, docs/safe_luffing.md and docs/lmi.md (and
the README lines that quote them), recomputed on the shipped default: the COLES 930 of
configs/coles930.yaml (flexible boom, boom.theory from the config: second_order).

Every chart number comes from the product's own commands, run here as subprocesses and
printed with the command line; this script only reads their CSVs and summarises them
(ranges, ratios). The few numbers that are not a command's output (minimum F_A of single
runs, rigid operator-motion tipping loads, loaded frequencies) use the package's functions,
as the tests do.

Run:  python benchmarks/operator_motion_numbers.py [--only operator,stops,lmi,luffing]
          [--out out/operator_motion_numbers] [--jobs 2] [--reuse] [--theory linear]
--reuse keeps command outputs already in --out. --theory linear runs the same on a copy of
the config with boom.theory: linear (give it its own --out, e.g.
out/operator_motion_numbers_linear): the linear-boom values the docs keep for comparison.
Cost on the shared 2-core machine (nice -n 10, --jobs 2): about 4 min (operator), 20 s
(stops), 2 min (lmi), 8 min (luffing). Prints tables; not a test.
"""
from __future__ import annotations

import argparse
import math
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "coles930.yaml"
CRANE = "coles930"
OPERATOR_RADII_M = [4, 6, 8, 10, 12, 14, 16, 17]
LMI_RADII_M = [6, 8, 10, 12, 14, 16]
OPERATOR_MOTIONS = ["from_radius", "to_radius", "lmi_stop"]


def run(cmd: list[str], out: Path, reuse: bool) -> Path:
    """Run a crane-chart command writing into ``out`` (skipped with --reuse if it exists)."""
    print("$", " ".join(cmd), flush=True)
    if reuse and out.exists():
        print("  (reused)")
        return out / CRANE if (out / CRANE).exists() else out
    t0, c0 = time.time(), resource.getrusage(resource.RUSAGE_CHILDREN)
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)
    print(f"  wall {time.time() - t0:.0f} s, CPU {cpu:.0f} s (all processes)")
    return out / CRANE if (out / CRANE).exists() else out


def sweep(args, name: str, *extra: str) -> Path:
    out = Path(args.out) / name
    return run(["crane-chart", "sweep", str(CONFIG), "--out", str(out), "--quiet",
                "--jobs", str(args.jobs), *extra], out, args.reuse)


def _theory() -> str:
    import yaml

    return yaml.safe_load(CONFIG.read_text())["boom"]["theory"]


def _span(values, fmt="{:.0f}") -> str:
    v = np.asarray(values, float)
    return f"{fmt.format(v.min())}–{fmt.format(v.max())}"


# --- operator motions -------------------------------------------------------------------

def operator_section(args) -> None:
    radii = ",".join(map(str, OPERATOR_RADII_M))
    charts = {"full": pd.read_csv(sweep(args, "full", "--motion", "full", "--times", "10",
                                        "--directions", "up", "--radii", radii) / "load_chart_full.csv")}
    for m in OPERATOR_MOTIONS:
        d = sweep(args, m, "--motion", m, "--times", "30,10", "--radii", radii)
        charts[m] = pd.read_csv(d / f"load_chart_{m}.csv")
    static = charts["full"].query("curve == 'static'").set_index("radius_m").tipping_load_kN
    cols = {"static": static, "full 10 s up": _curve(charts["full"], 10)}
    flags = {}
    for m in OPERATOR_MOTIONS:
        for T in (10, 30):
            cols[f"{m} {T} s"] = _curve(charts[m], T)
            flags[f"{m} {T} s"] = _curve(charts[m], T, "validity")
    table = pd.DataFrame(cols)
    print(f"\nTipping loads (kN), flexible boom, boom.theory: {_theory()}:")
    print(table.round(1).to_string())
    print("\nValidity flags (radii flagged):")
    for k, v in flags.items():
        bad = v[v != "ok"]
        print(f"  {k}: " + (", ".join(f"{r:g} m {f}" for r, f in bad.items()) or "none"))
    mid = table.loc[[r for r in table.index if r >= 6]]
    print("\nBelow static at 6–17 m (%), min–max:")
    for k in table.columns[1:]:
        print(f"  {k}: {_span(100 * (1 - mid[k] / mid.static))}")
    print("\nfrom_radius vs full 10 s up (% of full; negative: below):")
    for T in (10, 30):
        print(f"  {T} s: " + ", ".join(f"{r:g} m {100 * (a / b - 1):+.0f}"
                                        for r, a, b in zip(table.index, table[f"from_radius {T} s"],
                                                           table["full 10 s up"])))
    print("\nlmi_stop (0.3 s) vs to_radius (% of to_radius; negative: lmi_stop lower):")
    for T in (10, 30):
        print(f"  {T} s: " + ", ".join(f"{r:g} m {100 * (a / b - 1):+.1f}"
                                        for r, a, b in zip(table.index, table[f"lmi_stop {T} s"],
                                                           table[f"to_radius {T} s"])))
    if CONFIG.parent == ROOT / "configs":
        shipped_chart_starts()


def shipped_chart_starts() -> None:
    """The shipped chart's upward points at 4–8 m against the static capacity at the start
    of the upward run (0°, the lowest angle): how far the run starts beyond tipping."""
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.model.crane import build_model
    from flexcrane_cli.charts.tipping import static_tipping_load_N

    model = build_model(load_config(CONFIG))
    lo = model.theta_range_rad[0]
    cap0 = float(static_tipping_load_N(model, np.array([lo]))[0] / 1e3)
    df = pd.read_csv(ROOT / "charts" / CRANE / "load_chart.csv")
    up = df.query("curve == 'dynamic' and direction == 'up' and radius_m <= 8").tipping_load_kN
    print(f"\ncharts/{CRANE}/load_chart.csv, upward points at 4–8 m: {_span(up)} kN = "
          f"{_span(up / cap0, '{:.1f}')} x the static capacity at {np.degrees(lo):g}° ({cap0:.1f} kN)")


def _curve(df, T, column="tipping_load_kN"):
    return df.query("curve == 'dynamic' and motion_time_s == @T").set_index("radius_m")[column]


def stops_section(args) -> None:
    """Single runs: minimum F_A of to_radius vs lmi_stop (flexible, 14 m, 10 s) and the
    rigid operator-motion tipping loads the doc quotes (rigid: boom.theory plays no part)."""
    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.model.crane import build_model
    from flexcrane_cli.charts.operator_curves import operator_tipping_loads
    from flexcrane_cli.dynamics.simulate import settings_from_config, simulate_batch

    cfg = load_config(CONFIG)
    model = build_model(cfg)
    print(f"\nboom.theory = {cfg.boom.theory}, rigid = {model.rigid}")
    th = float(model.geometry.theta_at_radius(14.0))
    print("Flexible, 14 m, T = 10 s, min F_A over the run incl. the dwell (kN):")
    for kind in ("to_radius", "lmi_stop"):
        st = settings_from_config(cfg, motion_time_s=10.0, direction="down", motion_kind=kind,
                                  theta_chart_rad=th)
        _, _, FA = simulate_batch(model, st, [30.0, 38.0], jack_only=True)
        print(f"  {kind}: 30 kN {FA[0].min() / 1e3:.1f}, 38 kN {FA[1].min() / 1e3:.1f}")
    rigid = model.as_rigid()
    radii = np.array([11.0, 14.0, 17.0])
    print("Rigid, tipping loads (kN) at 11, 14, 17 m:")
    for T in (10.0, 30.0):
        to, _ = operator_tipping_loads(rigid, cfg, "to_radius", T, radii, 0.1)
        print(f"  T = {T:g} s to_radius ({cfg.ramp_s(T):g} s stop): {np.round(to, 2)}")
        for tau in (0.3, 0.6):
            lo, _ = operator_tipping_loads(rigid, cfg, "lmi_stop", T, radii, 0.1, stop_ramp_s=tau)
            print(f"  T = {T:g} s lmi_stop {tau:g} s: {np.round(lo, 2)}"
                  f"  ({', '.join(f'{100 * (a / b - 1):+.1f} %' for a, b in zip(lo, to))})")


# --- LMI ----------------------------------------------------------------------------------

def lmi_section(args) -> None:
    radii = ",".join(map(str, LMI_RADII_M))
    tables = {}
    for boom in ("flexible", "rigid"):
        for T in (10, 30):
            extra = ["--rigid"] if boom == "rigid" else []
            d = sweep(args, f"lmi_{boom}_{T}", "--radii", radii, "--times", str(T), "--lmi", *extra)
            tables[boom, T] = pd.read_csv(d / "lmi_table.csv")
    print("\nLMI excursion around the calibration (rated load, % of p_rest), per run:")
    for (boom, T), df in tables.items():
        dyn = df[df.motion != "rest"]
        print(f"  {boom} {T} s: min {_span(dyn.excursion_min_percent_at_angle, '{:.1f}')} %, "
              f"max {_span(dyn.excursion_max_percent_at_angle, '{:.1f}')} %")
        for d, g in dyn.groupby("direction"):
            print(f"    {d}: " + ", ".join(f"{r:g} m {a:+.0f}/{b:+.0f}" for r, a, b in
                                           zip(g.radius_m, g.excursion_min_percent_at_angle, g.excursion_max_percent_at_angle)))
    df = tables["flexible", 10]
    rest = df[(df.case == "rest, rated load") & (df.radius_m == 12)].iloc[0]
    up = df[(df.motion != "rest") & (df.direction == "up") & (df.radius_m == 12)].iloc[0]
    print(f"  flexible 10 s, 12 m up: rated {rest.load_kN:.1f} kN, rest {rest.pressure_bar:.1f} bar, "
          f"band {up.pressure_min_bar:.1f}–{up.pressure_max_bar:.1f} bar, at θ_R {up.pressure_bar:.1f} bar")

    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.charts.lmi import piston_area_m2, piston_force_at_rest_N
    from flexcrane_cli.dynamics.modal import loaded_frequencies_Hz
    from flexcrane_cli.model.crane import build_model

    cfg = load_config(CONFIG)
    model = build_model(cfg)
    print(f"  bore area {piston_area_m2(cfg):.5f} m²")
    rated = df[df.case == "rest, rated load"]
    f1 = [loaded_frequencies_Hz(model, math.radians(th), w * 1e3 / cfg.gravity_m_s2)[1]
          for th, w in zip(rated.theta_deg, rated.load_kN)]
    print("  first loaded boom mode at the rated loads (Hz): "
          + ", ".join(f"{r:g} m {f:.2f}" for r, f in zip(rated.radius_m, f1)))
    extremes_at_12m(cfg, model, float(rest.load_kN))
    th = float(model.geometry.theta_at_radius(10.0))
    flex = piston_force_at_rest_N(model, cfg, th, [50.0])[0]
    rig = piston_force_at_rest_N(model.as_rigid(), cfg, th, [50.0])[0]
    print(f"  at rest, 10 m, 50 kN: flexible/rigid piston force − 1 = {flex / rig - 1:+.2e}")


def extremes_at_12m(cfg, model, load_kN: float) -> None:
    """Where the LMI excursion peaks in the 10 s runs at 12 m (the lmi.py definition), with the
    load's swing angle then: which part of the motion sets the band."""
    from flexcrane_cli.charts.lmi import rest_pressure_curve_N
    from flexcrane_cli.dynamics.simulate import settings_from_config, simulate_batch

    for m, name in ((model, "flexible"), (model.as_rigid(), "rigid")):
        grid, F = rest_pressure_curve_N(m, cfg, [load_kN])
        th = float(m.geometry.theta_at_radius(12.0))
        for d in ("up", "down"):
            r = simulate_batch(m, settings_from_config(cfg, motion_time_s=10.0, direction=d), [load_kN])[0]
            rest = np.interp(r.theta, grid, F[0])
            ex = np.where(r.theta >= th - 1e-9, r.piston_force_N / rest - 1, np.nan)
            txt = [f"{100 * ex[i]:+.1f} % at t = {r.t[i]:.2f} s, {np.degrees(r.theta[i]):.1f}°, "
                   f"swing {np.degrees(r.swing_rad[i]):+.1f}°" for i in (np.nanargmin(ex), np.nanargmax(ex))]
            print(f"  12 m, 10 s {d}, {name}: min {txt[0]}; max {txt[1]}")
            if d == "up" and not m.rigid:
                ringing_frequency(m, r, r.piston_force_N / rest - 1, load_kN)


def ringing_frequency(model, r, excursion, load_kN: float) -> None:
    """Dominant frequency of the excursion in two windows of the 12 m up run, against the
    first loaded boom mode at rest over the boom angle (it rises with θ)."""
    from flexcrane_cli.dynamics.modal import loaded_frequencies_Hz

    dt = r.t[1] - r.t[0]
    for a, b in ((2.0, 5.0), (5.0, 8.0)):
        sel = (r.t >= a) & (r.t < b)
        x = excursion[sel] - excursion[sel].mean()
        f = np.fft.rfftfreq(8 * len(x), dt)
        X = np.abs(np.fft.rfft(x * np.hanning(len(x)), 8 * len(x)))
        X[f < 0.5] = 0  # above the load swing
        th = np.degrees(r.theta[sel])
        print(f"    t = {a:g}–{b:g} s ({th.min():.0f}–{th.max():.0f}°): {f[np.argmax(X)]:.2f} Hz, "
              f"|excursion| up to {100 * np.abs(x).max():.0f} %")
    mass = load_kN * 1e3 / model.gravity
    print("    first loaded boom mode at rest: " + ", ".join(
        f"{a}° {loaded_frequencies_Hz(model, math.radians(a), mass)[1]:.2f} Hz" for a in (15, 30, 45, 60, 75)))


# --- safe luffing time --------------------------------------------------------------------

def luffing_section(args) -> None:
    for name, extra in (("luffing", []),
                        ("luffing_40kN", ["--radii", ",".join(map(str, LMI_RADII_M)), "--loads", "40"])):
        out = Path(args.out) / name
        run(["crane-chart", "luffing-time", str(CONFIG), "--jobs", str(args.jobs), "--out", str(out),
             *extra], out, args.reuse)
        df = pd.read_csv(out / "safe_luffing_time.csv")
        cols = ["direction", "radius_m", "load_kN", "shortest_time_s", "bracket_low_s",
                "mean_boom_speed_deg_s", "non_monotone", "status", "validity"]
        print(df[cols].round(2).to_string(index=False))
        for d, g in df.groupby("direction"):
            ok = g[g.status == "ok"]
            if len(ok):
                print(f"  {d}: status ok at {', '.join(f'{r:g}' for r in ok.radius_m)} m: "
                      f"{_span(ok.shortest_time_s, '{:.1f}')} s, "
                      f"{_span(ok.mean_boom_speed_deg_s, '{:.1f}')} °/s")
            nm = g[g.non_monotone]
            for _, r in nm.iterrows():
                print(f"  {d} non-monotone at {r.radius_m:g} m: {r.status}")


SECTIONS = {"operator": operator_section, "stops": stops_section, "lmi": lmi_section,
            "luffing": luffing_section}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", default=",".join(SECTIONS))
    p.add_argument("--out", default=str(ROOT / "out" / "operator_motion_numbers"))
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--reuse", action="store_true")
    p.add_argument("--theory", choices=["linear", "second_order"],
                   help="override boom.theory (a copy of the config in --out; default: the config's)")
    args = p.parse_args()
    if args.theory:
        global CONFIG
        import yaml

        data = yaml.safe_load(CONFIG.read_text())
        data["boom"]["theory"] = args.theory
        copy = Path(args.out) / f"config_{args.theory}" / CONFIG.name
        copy.parent.mkdir(parents=True, exist_ok=True)
        copy.write_text(yaml.safe_dump(data, sort_keys=False))
        CONFIG = copy
        print(f"config: {CONFIG} (boom.theory: {args.theory})")
    for name in args.only.split(","):
        print(f"\n=== {name} ===")
        SECTIONS[name](args)


if __name__ == "__main__":
    main()
