"""The slewing chart (docs/slewing_motion.md §5): the dynamic tipping load of a slew with the load
swinging, per chart radius and slew time, beside the static values over the slew range and 360°.

For a radius R (the boom at θ_R) and a slew time T, a slew from ``slewing.from_to_deg[0]`` to
``[1]`` with ramps ``slewing.ramp_s`` and at rest after it for ``operator_motions.dwell_s``, at
least one swing period 2π√(ℓ/g) of the load (every phase of the swing after the stop): the
**dynamic tipping load** is the smallest hook load W for which some edge's margin
(:mod:`~flexcrane_cli.dynamics.slew_simulate`) falls to zero at some time of the run,

    g(W) = min over t and edges e of margin_e(t; W) / a_e ≤ 0

(a_e: the largest distance of a jack from the edge, so g is the "equivalent reaction" in N, as
F_A in the planar chart). Rigid boom: the swing does not depend on the load's mass, so every
margin is affine in W and two loads give W exactly. Flexible boom: the bracketing search of
:func:`~flexcrane_cli.charts.tipping.bracket_search`, started at the rigid value, per radius
(each radius is its own motion). The static columns are the closed forms of
:mod:`.slewing` (rigid crane at rest, rope vertical): the lowest over the slew range and over
360°.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
import pandas as pd

from ..dynamics.slew_motion import build_slew_crane, slew_settings_from_config
from ..dynamics.slew_simulate import simulate_slew_batch
from ..geometry.footprint import EDGE_NAMES, footprint_from_config
from .chart import rating_basis
from .plan import CurveTask
from .slewing import Sector, standard_sectors, static_sector_tipping_kN
from .tipping import SearchLog, rated_load_kN

SLEW_COLUMNS = ["curve", "slew_from_deg", "slew_to_deg", "slew_time_s", "radius_m", "theta_deg",
                "tipping_load_kN", "rated_load_kN", "ratio_to_static", "bracket_kN",
                "tipping_edge", "tipping_time_s", "dwell_s", "validity", "boom"]
RIGID_PROBE_LOADS_KN = (10.0, 20.0)  # any two loads: the rigid margins are affine in the load


def slew_problems(cfg, option: str = "--slew-motion") -> list[str]:
    """What a config lacks for the slewing motion (one line per problem), else []."""
    out = []
    if cfg.footprint is None:
        out.append(f"{option}: the config has no footprint section (jacks in plan and the "
                   f"slewing weight split; docs/slewing_motion.md)")
    elif cfg.footprint.superstructure_cg_z_m is None:
        out.append("footprint.superstructure_cg_z_m: missing: the slewing motion needs the height "
                   "of the turning part's centre (m, frame of points)")
    if option == "--slew-motion" and getattr(cfg, "slewing", None) is None:
        out.append(f"{option}: the config has no slewing section (ramp_s, times_s, from_to_deg; "
                   f"docs/slewing_motion.md)")
    return out


def slew_tasks(crane) -> list[CurveTask]:
    """One task per slew time of ``slewing.times_s`` (a :class:`plan.BuiltCrane`), every chart
    radius in each; ConfigError naming what is missing."""
    from ..config.messages import ConfigError

    cfg = crane.cfg
    problems = slew_problems(cfg)
    if problems:
        raise ConfigError(problems)
    lo, hi = cfg.slewing.from_to_deg
    radii = tuple(float(r) for r in cfg.chart.radii_m)
    return [CurveTask(crane, float(T), "slew", radii, float(cfg.chart.tolerance_kN),
                      slew=(math.radians(lo), math.radians(hi)))
            for T in cfg.slewing.times_s]


def _affine_tipping(t, margins_1, margins_2, w1, w2):
    """Smallest W (kN) with a + W b ≤ 0 anywhere (margins affine in W), its time and edge."""
    slope = (margins_2 - margins_1) / (w2 - w1)  # (nt, 4) N·m per kN
    base = margins_1 - w1 * slope
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(slope < 0, -base / slope, np.where(base <= 0, 0.0, np.inf))
    w = np.maximum(w, 0.0)
    i, k = np.unravel_index(int(np.argmin(w)), w.shape)
    return float(w[i, k]), float(t[i]), EDGE_NAMES[k]


def slew_point(crane, radius_m: float, slew_time_s: float, slew_rad, tolerance_kN: float,
               log: SearchLog | None = None, settings_overrides: dict | None = None) -> dict:
    """The dynamic tipping load of one radius and slew time (a :class:`plan.BuiltCrane`):
    dict(tipping_load_kN, bracket_kN, tipping_edge, tipping_time_s, validity)."""
    log = log or SearchLog()
    cfg, model = crane.cfg, crane.run_model
    fp = footprint_from_config(cfg)
    st = slew_settings_from_config(cfg, radius_m, slew_time_s, slew_from_rad=slew_rad[0],
                                   slew_to_rad=slew_rad[1], **(settings_overrides or {}))
    rigid = model if model.rigid else model.as_rigid()
    rcr = build_slew_crane(rigid, fp, radius_m, cfg)
    # at rest after the slew for at least one swing period: every phase of the swing once
    period = 2 * math.pi * math.sqrt(rcr.rope_length_m / rcr.gravity)
    st = replace(st, dwell_s=max(st.dwell_s, period))
    w1, w2 = RIGID_PROBE_LOADS_KN
    t, M = simulate_slew_batch(rcr, st, [w1, w2], margins_only=True)
    log.batch_done(2)
    W, t_tip, edge = _affine_tipping(t, M[0], M[1], w1, w2)
    bracket = 0.0
    cr = rcr
    flags_at = {}
    if not model.rigid:
        cr = build_slew_crane(model, fp, radius_m, cfg, cfg.slewing.lateral_modes
                              if getattr(cfg, "slewing", None) is not None else 0)
        found = {}

        def g_of_loads(loads):
            res = simulate_slew_batch(cr, st, loads)
            log.batch_done(len(loads))
            out = []
            for w, r in zip(loads, res):
                eq = r.margins_Nm / r.edge_lever_m[None]
                i, k = np.unravel_index(int(np.argmin(eq)), eq.shape)
                found[w] = (float(r.t[i]), EDGE_NAMES[k])
                flags_at[w] = [name for name, v in r.flags.items() if v.any()]
                out.append(float(eq[i, k]))
            return out

        lo, hi = bracket_root(g_of_loads, W, tolerance_kN, tuple(cfg.chart.scan_factors_of_rigid))
        W = lo if np.isfinite(hi) else math.inf  # the safe end: the largest load known to stand
        bracket = hi - lo
        if np.isfinite(hi):
            t_tip, edge = found[hi]
    validity = "no tipping found"
    if np.isfinite(W) and W > 0:
        if flags_at:  # the run at the tipping end of the bracket (within the tolerance of W)
            fired = flags_at[hi]
        else:
            r = simulate_slew_batch(cr, st, [W])[0]
            log.batch_done(1)
            fired = [k for k, v in r.flags.items() if v.any()]
        validity = "ok" if not fired else "+".join(fired)
    return dict(tipping_load_kN=W, bracket_kN=bracket, tipping_edge=edge, tipping_time_s=t_tip,
                dwell_s=st.dwell_s, validity=validity)


def bracket_root(g_of_loads, guess_kN: float, tolerance_kN: float, scan_factors=(0.97, 1.03),
                 max_rounds: int = 30) -> tuple[float, float]:
    """[lo, hi] with g(lo) > 0 ≥ g(hi), hi − lo ≤ tolerance, hi the smallest sampled load that
    tips (g need not be monotone: the bracket is always the one below the lowest tipping
    sample). ``g_of_loads(list of kN) -> list of g``; every round's loads are evaluated together.
    The scan ``guess × scan_factors``, then secant steps (at most ×1.5 up, ×0.5 down) until both
    sides are sampled, then per round the two loads ±0.45 tolerance around the regula-falsi
    root (and the midpoint when the bracket did not halve): the planar chart's refinement
    (docs/model.md §6.4) without its fragility probes. hi = inf when nothing tips up to 20 ×
    the guess."""
    samples: dict[float, float] = {}
    cap = 20.0 * guess_kN

    def evaluate(loads):
        new = sorted({float(w) for w in loads if w > 0} - set(samples))
        if new:
            samples.update(zip(new, g_of_loads(new)))

    evaluate([guess_kN * f for f in scan_factors])
    last = math.inf
    for _ in range(max_rounds):
        W = np.array(sorted(samples))
        G = np.array([samples[w] for w in W])
        tips = np.nonzero(G <= 0)[0]
        if not len(tips):  # nothing tips yet: go up
            if W[-1] >= cap:
                return float(W[-1]), math.inf
            step = W[-1] * 1.5
            if len(W) > 1 and G[-1] < G[-2]:
                step = min(step, W[-1] - G[-1] * (W[-1] - W[-2]) / (G[-1] - G[-2]))
            evaluate([min(step, cap), min(step * 1.02, cap)])
            continue
        j = int(tips[0])
        if j == 0:  # the lowest sample tips: go down
            step = W[0] * 0.5
            if len(W) > 1 and G[1] < G[0]:
                step = max(step, W[0] - G[0] * (W[1] - W[0]) / (G[1] - G[0]))
            evaluate([step * 0.98, step])
            continue
        lo, hi = float(W[j - 1]), float(W[j])
        if hi - lo <= tolerance_kN * (1 + 1e-9):
            return lo, hi
        root = lo + (hi - lo) * G[j - 1] / (G[j - 1] - G[j])
        inner = (lo + 0.02 * (hi - lo), hi - 0.02 * (hi - lo))
        pts = [min(max(root + d, inner[0]), inner[1]) for d in (-0.45 * tolerance_kN, 0.45 * tolerance_kN)]
        if hi - lo > 0.5 * last:
            pts.append(0.5 * (lo + hi))
        last = hi - lo
        evaluate(pts)
    W = np.array(sorted(samples))
    G = np.array([samples[w] for w in W])
    tips = np.nonzero(G <= 0)[0]
    j = int(tips[0]) if len(tips) else None
    return (float(W[j - 1]) if j else 0.0), (float(W[j]) if j is not None else math.inf)


def run_slew_task(task: CurveTask, progress=None) -> dict:
    """Dynamic tipping loads of one slew time at every chart radius: rows plus statistics.
    ``progress``: None or a callable receiving an event dict per radius done (as
    :func:`~flexcrane_cli.charts.chart.run_task`'s 'batch' events)."""
    t0 = time.perf_counter()
    crane = task.crane
    log = SearchLog()
    lo, hi = task.slew
    rows = []
    for r in task.radii_m:
        p = slew_point(crane, r, task.motion_time_s, task.slew, task.tolerance_kN, log)
        if progress is not None:
            try:
                progress(dict(tag=task.tag, label=task.label, event="batch",
                              n_batches=log.n_batches, n_simulations=log.n_simulations,
                              elapsed_s=time.perf_counter() - t0))
            except Exception:  # progress must never break the computation
                pass
        rows.append(dict(curve="dynamic", slew_from_deg=math.degrees(lo), slew_to_deg=math.degrees(hi),
                         slew_time_s=task.motion_time_s, radius_m=r,
                         theta_deg=math.degrees(float(crane.model.geometry.theta_at_radius(r))),
                         boom="rigid" if crane.run_model.rigid else "flexible", **p))
    return dict(kind="slew", rows=rows, n_simulations=log.n_simulations, n_batches=log.n_batches,
                wall_s=time.perf_counter() - t0, label=task.label)


def static_rows(crane, radii_m, slew_deg) -> list[dict]:
    """The static tipping loads (closed form, ``crane.model``) over the slew range and 360°."""
    cfg, model = crane.cfg, crane.model
    fp = footprint_from_config(cfg)
    radii = np.asarray(radii_m, float)
    theta = model.geometry.theta_at_radius(radii)
    lo, hi = sorted(slew_deg)
    out = []
    for curve, sector in (("static_slew_range", Sector("range", math.radians(lo), math.radians(hi))),
                          ("static_360", standard_sectors(fp)["360"])):
        w = static_sector_tipping_kN(model, fp, sector, theta)
        out += [dict(curve=curve, slew_from_deg=slew_deg[0], slew_to_deg=slew_deg[1],
                     slew_time_s=np.nan, radius_m=r, theta_deg=math.degrees(th),
                     tipping_load_kN=wi, validity="ok", boom="rigid")
                for r, th, wi in zip(radii, theta, w)]
    return out


def assemble_slew_chart(crane, tasks: list[CurveTask], dynamic_rows: list[dict]) -> pd.DataFrame:
    """slew_chart.csv: the static rows, the dynamic rows (longest slew first) with their ratio to
    the static value over the slew range, and the rated loads (the chart's rating basis)."""
    ch = crane.cfg.chart
    lo, hi = (math.degrees(a) for a in tasks[0].slew)
    df = pd.DataFrame(static_rows(crane, tasks[0].radii_m, (lo, hi)) + list(dynamic_rows))
    static = df[df.curve == "static_slew_range"].set_index("radius_m").tipping_load_kN
    df["ratio_to_static"] = np.where(df.curve == "dynamic",
                                     df.tipping_load_kN / df.radius_m.map(static), np.nan)
    df["rated_load_kN"] = rated_load_kN(df.tipping_load_kN, ch.safety_factor, ch.stability_percent,
                                        ch.structural_limit_kN)
    for c in SLEW_COLUMNS:
        if c not in df:
            df[c] = np.nan if c not in ("tipping_edge", "validity", "boom") else ""
    order = {"static_slew_range": 0, "static_360": 1, "dynamic": 2}
    df = df.assign(_o=df.curve.map(order)).sort_values(
        ["_o", "slew_time_s", "radius_m"], ascending=[True, False, True], na_position="first")
    return df[SLEW_COLUMNS].reset_index(drop=True)


def load_chart_rows(slew_df: pd.DataFrame) -> list[dict]:
    """The rows the load chart's envelope (and the rated chart) take from the slewing chart:
    ``slewing`` per slew time (dynamic) and ``slewing_static`` (at rest over the slew range),
    direction = the slew range (``0-90deg``)."""
    out = []
    for _, r in slew_df[slew_df.curve.isin(["dynamic", "static_slew_range"])].iterrows():
        span = f"{r.slew_from_deg:g}-{r.slew_to_deg:g}deg"
        dyn = r.curve == "dynamic"
        out.append(dict(curve="slewing" if dyn else "slewing_static", direction=span,
                        motion_time_s=r.slew_time_s if dyn else np.nan, radius_m=r.radius_m,
                        theta_deg=r.theta_deg, tipping_load_kN=r.tipping_load_kN,
                        bracket_kN=r.bracket_kN if dyn else np.nan, validity=r.validity))
    return out


# --- glue for ``crane-chart sweep --slew-motion`` -------------------------------------------
def split(results: list) -> tuple[list, list]:
    """(the other results and failed slew results, successful slew results)."""
    ok = [r for r in results if r.get("kind") == "slew" and "error" not in r]
    return [r for r in results if not (r.get("kind") == "slew" and "error" not in r)], ok


def chart_parts(crane, stasks: list, results: list):
    """(slew chart DataFrame, rows for the load chart) of a sweep, or (None, []) without slew
    tasks."""
    if not stasks:
        return None, []
    df = assemble_slew_chart(crane, stasks, [row for r in results for row in r["rows"]])
    return df, load_chart_rows(df)


def writer(crane, stasks: list, results: list, df, manifest: dict, figure):
    """A function staging slew_chart.csv and slew_chart.png (``figure(df, crane name, rating
    note)``, :func:`~flexcrane_cli.io.slew_figures.slew_chart_figure`) and noting the slews in
    the manifest; None without slew tasks."""
    if df is None:
        return None
    cfg = crane.cfg
    lo, hi = cfg.slewing.from_to_deg
    manifest["slewing_motion"] = dict(
        from_to_deg=[lo, hi], times_s=[t.motion_time_s for t in stasks], ramp_s=cfg.slewing.ramp_s,
        dwell_rule=f"at rest after the slew for max(operator_motions.dwell_s = "
                   f"{cfg.operator_motions.dwell_s:g} s, one swing period); per radius: "
                   f"slew_chart.csv dwell_s",
        lateral_modes=cfg.slewing.lateral_modes,
        n_simulations=sum(r["n_simulations"] for r in results),
        tasks=[{k: r[k] for k in ("label", "n_simulations", "n_batches")} for r in results])
    note = rating_basis(cfg.chart)["text"]

    def write(stage):
        stage.write_csv("slew_chart.csv", df, float_format="%.6g")
        stage.save_figure("slew_chart.png", figure(df, cfg.name, note))
    return write
