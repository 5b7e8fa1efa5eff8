"""LMI table: the luffing-cylinder pressure a load-moment indicator reads (docs/lmi.md).

p = F_piston / A_piston, with A_piston = π d² / 4 from the cylinder bore d
(``cylinder.inner_diameter_m``) and F_piston the hydraulic force between piston and cylinder
(the joint multiplier of :mod:`forces`). At rest (boom held at θ_R, load hanging still,
boom in static equilibrium) this is the LMI's calibration curve; during a chart motion the
reading swings around it: the peaks over the deciding part of the motion give the dynamic
margin an LMI must allow for.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..dynamics.motion import MOTION_DIRECTION
from ..dynamics.simulate import settings_from_config, simulate_batch
from .coverage import chart_definitions

BAR = 1e5  # Pa
KN = 1000.0
_REST_S = 0.02  # s simulated at rest (the state at t = 0 is the static one)
_INSIDE = 1e-9


def piston_area_m2(cfg) -> float:
    """A = π d² / 4 with the bore d = ``cylinder.inner_diameter_m``."""
    return math.pi * cfg.cylinder.inner_diameter_m ** 2 / 4


def piston_force_at_rest_N(model, cfg, theta_rad: float, loads_kN) -> np.ndarray:
    """Piston force (N) with the boom held at θ and each hook load hanging at rest."""
    st = settings_from_config(cfg, motion_time_s=_REST_S, motion_kind="rest",
                              theta_chart_rad=float(theta_rad), dwell_s=_REST_S, ramp_s=_REST_S / 4,
                              output_step_s=_REST_S / 2)
    res = simulate_batch(model, st, [float(w) for w in loads_kN])
    return np.array([r.piston_force_N[0] for r in res])


def chart_motions(cfg, motion: str = "full") -> list[tuple[float, str]]:
    """(T, direction) of every curve of the chart for a motion definition."""
    dirs = cfg.motion.directions if motion == "full" else [MOTION_DIRECTION[motion]]
    return [(float(T), d) for T in cfg.motion.times_s for d in dirs]


def rest_pressure_curve_N(model, cfg, loads_kN, n_angles: int = 31):
    """Piston force at rest on an even grid of boom angles over the working range, for each
    load: (θ grid (n,), F (n_loads, n)). Interpolating it gives the calibration value at
    any angle of a run (linear on 31 angles: < 0.1 %, tested)."""
    lo, hi = model.theta_range_rad
    grid = np.linspace(lo, hi, n_angles)
    F = np.array([piston_force_at_rest_N(model, cfg, th, loads_kN) for th in grid]).T
    return grid, F


def lmi_table(model, cfg, radii_m, rated_kN, tipping_kN, motion: str | None = "full") -> pd.DataFrame:
    """Long table: at rest (rated and tipping load) and per chart motion (rated load) the
    piston force and the pressure at each chart radius; ``motion`` None: every definition of
    ``chart.covered_motions`` (the default chart's).

    Dynamic rows: the reading when the boom passes (or stops at) θ_R, and the band an LMI
    sees around its calibration: p_rest(θ_R) + min and max over the deciding part of the
    motion (θ ≥ θ_R for the full-range motion, the whole run for the operator motions) of the
    excursion p(t) − p_rest(θ(t)) of the same load (docs/lmi.md, "Columns")."""
    A = piston_area_m2(cfg)
    geo = model.geometry
    radii_m = np.asarray(radii_m, float)
    theta = geo.theta_at_radius(radii_m)
    rows = []
    for r, th, wr, wt in zip(radii_m, theta, rated_kN, tipping_kN):
        loads = [w for w in (wr, wt) if np.isfinite(w) and w > 0]
        F = dict(zip(loads, piston_force_at_rest_N(model, cfg, th, loads)))
        for case, w in (("rest, rated load", wr), ("rest, tipping load", wt)):
            if w in F:
                rows.append(_row(case, "rest", "", np.nan, r, th, w, F[w], F[w], F[w], A))
    rated = _positive(rated_kN)
    if not rated:
        return pd.DataFrame(rows)
    grid, F_rest = rest_pressure_curve_N(model, cfg, rated)
    rest = {w: (grid, F_rest[i]) for i, w in enumerate(rated)}
    for motion, T, d in [(m, T, d) for m in chart_definitions(cfg, motion)
                         for T, d in chart_motions(cfg, m)]:
        label = f"{T:g} s {d if motion == 'full' else motion}, rated load"
        if motion == "full":
            st = settings_from_config(cfg, motion_time_s=T, direction=d)
            res = _by_load(simulate_batch(model, st, rated))
            for r, th, w in zip(radii_m, theta, rated_kN):
                if w in res:
                    rows.append(_dynamic_row(label, motion, d, T, r, th, w, res[w], rest[w], A))
            continue
        for r, th, w in zip(radii_m, theta, rated_kN):
            if not (np.isfinite(w) and w > 0):
                continue
            st = settings_from_config(cfg, motion_time_s=T, direction=d, motion_kind=motion,
                                      theta_chart_rad=float(th))
            res = simulate_batch(model, st, [w])[0]
            rows.append(_dynamic_row(label, motion, d, T, r, th, w, res, rest[w], A))
    return pd.DataFrame(rows)


def _positive(loads):
    return sorted({float(w) for w in loads if np.isfinite(w) and w > 0})


def _by_load(results):
    return {r.settings.load_kN: r for r in results}


def _dynamic_row(case, motion, d, T, r, th, w, res, rest, A):
    grid, F_rest = rest
    part = res.theta >= th - _INSIDE
    excursion = res.piston_force_N[part] - np.interp(res.theta[part], grid, F_rest)
    F_R_rest = float(np.interp(th, grid, F_rest))
    F_R = float(res.piston_force_N[np.argmin(np.abs(res.theta - th))])  # first pass at θ_R
    row = _row(case, motion, d, T, r, th, w, F_R, min(F_R_rest + excursion.min(), F_R),
               max(F_R_rest + excursion.max(), F_R), A, F_R_rest)
    rel = excursion / np.interp(res.theta[part], grid, F_rest)  # against p_rest at θ(t) itself
    i_min, i_max = int(np.argmin(rel)), int(np.argmax(rel))
    th_part = res.theta[part]
    row.update(excursion_min_percent_at_angle=100 * rel[i_min],
               excursion_min_theta_deg=math.degrees(th_part[i_min]),
               excursion_max_percent_at_angle=100 * rel[i_max],
               excursion_max_theta_deg=math.degrees(th_part[i_max]))
    return row


def _row(case, motion, d, T, r, th, w, F_at, F_min, F_max, A, F_rest=None):
    """One row; ``band_*_percent`` = 100 (pressure_*_bar / rest_pressure_bar − 1), from the
    row's own columns (docs/lmi.md)."""
    F_rest = F_at if F_rest is None else F_rest
    return dict(case=case, motion=motion, direction=d, motion_time_s=T, radius_m=r,
                theta_deg=math.degrees(th), load_kN=w, piston_force_kN=F_at / KN,
                pressure_bar=F_at / A / BAR, rest_pressure_bar=F_rest / A / BAR,
                pressure_min_bar=F_min / A / BAR, pressure_max_bar=F_max / A / BAR,
                band_min_percent=100 * (F_min / F_rest - 1), band_max_percent=100 * (F_max / F_rest - 1),
                excursion_min_percent_at_angle=0.0, excursion_min_theta_deg=math.degrees(th),
                excursion_max_percent_at_angle=0.0, excursion_max_theta_deg=math.degrees(th))
