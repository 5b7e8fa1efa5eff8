"""Load-chart curves for the operator motions (docs/operator_motions.md).

With the paper's full-range motion one run serves every chart radius. An operator motion
starts or stops *at* the chart radius, so every radius has its own motion: the search runs
one radius at a time, with the loads of each round batched in one integration as before.
The chart point is the smallest hook load whose run has F_A ≤ 0 anywhere (the whole run is
at boom angles θ ≥ θ_R, the dwell at rest included).
"""
from __future__ import annotations

import math
import time

import numpy as np

from ..dynamics.motion import MOTION_DIRECTION
from ..dynamics.simulate import settings_from_config, simulate_batch
from .numerics import check_unloaded, motion_key, self_check_radii
from .tipping import SearchLog, dynamic_tipping_loads, rigid_tipping_loads_kN

# the chart criterion takes F_A at θ ≥ θ_R; evaluating it at a radius larger by this fraction
# keeps the samples at rest at θ_R (equal to θ_R up to round-off) inside the deciding part
_RADIUS_INSIDE = 1e-9


def operator_settings(cfg, kind: str, motion_time_s: float, theta_chart_rad: float,
                      ramp_s: float | None = None, **overrides):
    """Run settings of an operator motion (speed of the full-range motion in T) at θ_R."""
    return settings_from_config(cfg, motion_time_s=motion_time_s, direction=MOTION_DIRECTION[kind],
                                motion_kind=kind, theta_chart_rad=float(theta_chart_rad),
                                ramp_s=ramp_s, **overrides)


def operator_tipping_loads(model, cfg, kind: str, motion_time_s: float, radii_m, tolerance_kN: float,
                           ramp_s: float | None = None, log: SearchLog | None = None,
                           **overrides) -> tuple[np.ndarray, list]:
    """Tipping loads (kN) and chart points of an operator motion, radius by radius.

    Rigid boom: exact from two loads (F_A affine in W). Flexible: the bracketed search of
    :func:`~flexcrane_cli.charts.tipping.dynamic_tipping_loads` started at the rigid value.
    """
    log = log or SearchLog()
    loads, points = [], []
    for r in np.asarray(radii_m, float):
        th = float(model.geometry.theta_at_radius(r))
        st = operator_settings(cfg, kind, motion_time_s, th, ramp_s, **overrides)
        r_eval = np.array([r * (1 + _RADIUS_INSIDE)])
        check_unloaded(model, st, f"{motion_key(cfg, motion_time_s, kind)} at R = {r:g} m", log)
        guess = rigid_tipping_loads_kN(model, st, r_eval, log)
        if model.rigid:
            loads.append(float(guess[0]))
            points.append(None)
            continue
        sub = SearchLog()
        p = dynamic_tipping_loads(model, st, r_eval, tolerance_kN, guess, log=sub)[0]
        log.n_simulations += sub.n_simulations
        log.n_batches += sub.n_batches
        loads.append(p.tipping_load_kN)
        points.append(p)
    return np.array(loads), points


def run_operator_task(task) -> dict:
    """One chart curve (a :class:`plan.CurveTask` with ``motion`` ≠ "full"): rows + statistics."""
    t0 = time.perf_counter()
    cfg, model = task.crane.cfg, task.crane.run_model
    log = SearchLog()
    radii = np.array(task.radii_m)
    loads, points = operator_tipping_loads(model, cfg, task.motion, task.motion_time_s, radii,
                                           task.tolerance_kN, task.ramp_s, log)
    self_check = self_check_radii(  # halved solver tolerances at a sample (docs/numerics.md)
        model, lambda i: operator_settings(cfg, task.motion, task.motion_time_s,
                                           float(model.geometry.theta_at_radius(radii[i])),
                                           task.ramp_s),
        radii * (1 + _RADIUS_INSIDE), None if model.rigid else points, loads, task.tolerance_kN,
        task.label, log)
    rows = []
    for i, r in enumerate(radii):
        th = float(model.geometry.theta_at_radius(r))
        st = operator_settings(cfg, task.motion, task.motion_time_s, th, task.ramp_s)
        validity = _validity(model, st, loads[i])
        log.n_simulations += int(np.isfinite(loads[i]))
        p = points[i]
        rows.append(dict(curve="dynamic", direction=task.direction, motion_time_s=task.motion_time_s,
                         radius_m=r, theta_deg=math.degrees(th), tipping_load_kN=loads[i],
                         bracket_kN=p.bracket_kN if p else 0.0,
                         fragile_plus2kN_kN=p.fragile_plus_kN if p else np.nan,
                         fragile_minus2kN_kN=p.fragile_minus_kN if p else np.nan,
                         validity=validity))
    return dict(kind="chart", rows=rows, n_simulations=log.n_simulations, n_batches=log.n_batches,
                wall_s=time.perf_counter() - t0, label=task.label, self_check=self_check)


def _validity(model, settings, load_kN: float) -> str:
    """Model-validity flags of the run at the chart load over the whole run ('ok' or the
    flags that fired); the operator motion's whole run decides its chart point."""
    if not (np.isfinite(load_kN) and load_kN > 0):
        return "no tipping found"
    flags = simulate_batch(model, settings, [load_kN])[0].flags
    fired = [k for k, v in flags.items() if v.any()]
    return "ok" if not fired else "+".join(fired)
