"""Load charts per slewing sector (docs/slewing.md): orchestration over :mod:`~flexcrane_cli.charts.slewing`
(the files and the figure: :mod:`~flexcrane_cli.io.sector_figures`).

One task per motion time and direction covers every requested sector: each simulated hook
load gives V(t) and M_S(t) once (the moving bodies' loads on the chassis, about the slew axis);
every sector's reaction follows from them without re-simulating. The search is the planar
chart's (:func:`~flexcrane_cli.charts.tipping.dynamic_tipping_loads`) with one column per (sector, radius), all
columns sharing every simulation: so the 360° chart never exceeds a sector's chart.
"""
from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd

from ..dynamics.simulate import settings_from_config, simulate_batch
from .plan import CurveTask
from .slewing import (Sector, first_tipping_affine_kN, footprint_from_config, parse_slew,
                      sector_lines, sector_reaction_N, static_sector_tipping_kN)
from .numerics import (check_brackets, check_converged, check_exact, check_loads_stand, halved,
                       sample)
from .tipping import SearchLog, dynamic_tipping_loads, min_reaction_beyond, rated_load_kN

SECTOR_COLUMNS = ["sector", "slew_from_deg", "slew_to_deg", "curve", "direction", "motion_time_s",
                  "radius_m", "theta_deg", "tipping_load_kN", "rated_load_kN", "governing_curve",
                  "bracket_kN", "validity"]
RIGID_PROBE_LOADS_KN = (10.0, 20.0)  # any two loads: the rigid reactions are affine in the load


def sector_tasks(crane, slew: str) -> list[CurveTask]:
    """Sector tasks of a crane (a :class:`plan.BuiltCrane`) for ``--slew``: one per motion time
    and direction, every sector in each; ConfigError naming the option or the section."""
    from ..config.messages import ConfigError

    cfg = crane.cfg
    if cfg.footprint is None:
        raise ConfigError([f"--slew: {slew!r}: the config has no footprint section (jacks in "
                           f"plan and the slewing weight split); see docs/slewing.md"])
    try:
        sectors = parse_slew(slew, footprint_from_config(cfg))
    except ValueError as exc:
        raise ConfigError([f"--slew: {exc}"]) from None
    gr = getattr(cfg, "ground", None)
    if gr is not None and gr.tilt_percent > 0:  # docs/load_cases.md §2
        raise ConfigError([f"ground.tilt_percent: {gr.tilt_percent:g}: --slew charts a level stand "
                           f"only: on a slope the motion itself changes with the slew angle, "
                           f"which the sector search does not model (the planar charts and "
                           f"charts.slewing.static_sector_tipping_kN do take the slope); use 0 "
                           f"with --slew"])
    radii = tuple(float(r) for r in cfg.chart.radii_m)
    secs = tuple((s.name, s.lo_rad, s.hi_rad) for s in sectors)
    return [CurveTask(crane, float(T), d, radii, float(cfg.chart.tolerance_kN), sectors=secs)
            for T in cfg.motion.times_s for d in cfg.motion.directions]


def slew_axis_loads(model, settings, loads_kN):
    """θ(t), V (n_loads, nt) and M_S (n_loads, nt): the moving bodies' vertical force on the
    chassis and its moment about the slew axis at ground height, from two moment histories."""
    fp_x, z_g = model.geometry.slew_axis_x, model.geometry.jack_front[1]
    _, theta, M = simulate_batch(model, settings, loads_kN,
                                 chassis_moments_about=[(fp_x, z_g), (fp_x + 1.0, z_g)])
    return theta, M[:, 0] - M[:, 1], M[:, 0]  # M_{P+x̂} = M_P − 1 m · V


def rigid_sector_tipping_kN(model, fp, settings, sectors, radii_m, log=None) -> np.ndarray:
    """Exact rigid-boom tipping loads per sector and radius (n_sectors, n_radii): every edge
    line is affine in the load, so two loads give each line's root; the lowest line decides."""
    rigid = model if model.rigid else model.as_rigid()
    w1, w2 = RIGID_PROBE_LOADS_KN
    theta, V, M = slew_axis_loads(rigid, settings, [w1, w2])
    if log is not None:
        log.n_simulations += 2
        log.n_batches += 1
    theta_R = rigid.geometry.theta_at_radius(np.asarray(radii_m, float))
    out = []
    for s in sectors:
        lines = sector_lines(fp, V, M, s)  # (2, 8, nt)
        slope = (lines[1] - lines[0]) / (w2 - w1)
        base = lines[0] - w1 * slope
        out.append(first_tipping_affine_kN(theta, base, slope, theta_R).min(0))
    return np.array(out)


def run_sector_task(task: CurveTask) -> dict:
    """Dynamic tipping loads of one motion for every sector: rows plus search statistics."""
    from .chart import _validity_at

    t0 = time.perf_counter()
    cfg, model = task.crane.cfg, task.crane.run_model
    fp = footprint_from_config(cfg)
    sectors = [Sector(*s) for s in task.sectors]
    st = settings_from_config(cfg, motion_time_s=task.motion_time_s, direction=task.direction)
    radii = np.array(task.radii_m)
    theta_R = model.geometry.theta_at_radius(radii)
    log = SearchLog()
    guess = rigid_sector_tipping_kN(model, fp, st, sectors, radii, log)  # (ns, nr)
    ns, nr = guess.shape
    names = [f"in sector {s.name} at R = {r:g} m ({task.label})" for s in sectors for r in radii]
    stands = lambda loads: check_loads_stand(model, np.tile(radii, ns), loads, names)  # noqa: E731

    def g_of(settings):
        def g_of_loads(chunk):
            theta, V, M = slew_axis_loads(model, settings, chunk)
            return np.concatenate([min_reaction_beyond(theta, sector_reaction_N(fp, V, M, s), theta_R)
                                   for s in sectors], axis=-1)
        return g_of_loads

    if model.rigid and model.load_case.load_drag_is_affine:
        loads, brackets = guess.ravel(), np.zeros(ns * nr)
        stands(loads)
        self_check = check_exact(  # halved solver tolerances (docs/numerics.md)
            lambda: rigid_sector_tipping_kN(model, fp, halved(st), sectors, radii).ravel(), loads,
            task.tolerance_kN, st, names, 2, log)
    else:
        points = dynamic_tipping_loads(model, st, np.tile(radii, ns), task.tolerance_kN,
                                       guess.ravel(), log=log, g_of_loads=g_of(st))
        loads = np.array([p.tipping_load_kN for p in points])
        brackets = np.array([p.bracket_kN for p in points])
        check_converged(points, task.tolerance_kN, names)
        stands(loads)
        self_check = check_brackets(g_of(halved(st)), points, sample(len(points)),
                                    task.tolerance_kN, st, names, log)
    validity = _validity_at(model, st, list(loads), np.tile(theta_R, ns))
    log.n_simulations += len({w for w in loads if np.isfinite(w)})
    rows = []
    for k, s in enumerate(sectors):
        for i, r in enumerate(radii):
            j = k * nr + i
            rows.append(dict(sector=s.name, slew_from_deg=s.range_deg[0], slew_to_deg=s.range_deg[1],
                             curve="dynamic", direction=task.direction,
                             motion_time_s=task.motion_time_s, radius_m=r,
                             theta_deg=math.degrees(theta_R[i]), tipping_load_kN=loads[j],
                             bracket_kN=brackets[j], validity=validity[j]))
    return dict(kind="sector", rows=rows, n_simulations=log.n_simulations, n_batches=log.n_batches,
                wall_s=time.perf_counter() - t0, label=task.label, self_check=self_check)


def assemble_sector_chart(crane, tasks: list[CurveTask], dynamic_rows: list[dict]) -> pd.DataFrame:
    """Per sector: the static curve (closed form, on ``crane.model``), the dynamic curves, the
    envelope (lowest per radius, governing curve named) and the rated loads."""
    cfg, model = crane.cfg, crane.model
    fp = footprint_from_config(cfg)
    ch = cfg.chart
    radii = np.array(tasks[0].radii_m, float)
    theta = model.geometry.theta_at_radius(radii)
    dyn = pd.DataFrame(dynamic_rows)
    parts = []
    for name, lo, hi in tasks[0].sectors:
        s = Sector(name, lo, hi)
        static = static_sector_tipping_kN(model, fp, s, theta)
        sdf = pd.DataFrame(dict(sector=name, slew_from_deg=s.range_deg[0], slew_to_deg=s.range_deg[1],
                                curve="static", direction="", motion_time_s=np.nan, radius_m=radii,
                                theta_deg=np.degrees(theta), tipping_load_kN=static, validity="ok"))
        mine = pd.concat([sdf, dyn[dyn.sector == name]], ignore_index=True)
        env = []
        for r in radii:
            at = mine[np.isclose(mine.radius_m, r)]
            g = at.loc[at.tipping_load_kN.astype(float).idxmin()]
            gov = "static" if g.curve == "static" else f"dynamic {g.motion_time_s:g} s {g.direction}"
            env.append(dict(g) | dict(curve="envelope", direction="", motion_time_s=np.nan,
                                      bracket_kN=np.nan, governing_curve=gov))
        parts += [mine, pd.DataFrame(env)]
    df = pd.concat(parts, ignore_index=True)
    df["rated_load_kN"] = rated_load_kN(df.tipping_load_kN, ch.safety_factor, ch.stability_percent,
                                        ch.structural_limit_kN)
    for c in SECTOR_COLUMNS:
        if c not in df:
            df[c] = np.nan if c != "governing_curve" else ""
    df["governing_curve"] = df["governing_curve"].fillna("")
    return df[SECTOR_COLUMNS].reset_index(drop=True)


# --- glue for ``crane-chart sweep --slew`` --------------------------------------------------
def split(results: list) -> tuple[list, list]:
    """(chart results and failed sector results, successful sector results)."""
    sec = [r for r in results if r.get("kind") == "sector" and "error" not in r]
    return [r for r in results if not (r.get("kind") == "sector" and "error" not in r)], sec
