"""Load-chart curves for the operator motions (docs/operator_motions.md).

With the paper's full-range motion one run serves every chart radius. An operator motion
starts or stops *at* the chart radius, so every radius has its own motion and its own search
(:func:`~flexcrane_cli.charts.tipping.bracket_rounds`, one column each). The searches of all
radii run in lock-step rounds: every (radius, load) run of a round goes to one
:func:`~flexcrane_cli.dynamics.simulate.simulate_rows` call. The first guess is the one of the
full-range search (:func:`~flexcrane_cli.charts.tipping.first_guess_kN`): the exact rigid
chart point of the same motion, scaled by the static sag ratio at R.

The chart point is the smallest hook load whose run has F_A ≤ 0 anywhere (the whole run is
at boom angles θ ≥ θ_R, the dwell at rest included).
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from ..dynamics.motion import MOTION_DIRECTION
from ..dynamics.simulate import settings_from_config, simulate_rows
from .numerics import check_unloaded, motion_key, self_check_radii
from .plan import progress_reporter
from .tipping import (ChartPoint, SearchLog, bracket_rounds, first_guess_kN, min_reaction_beyond,
                      new_loads, rigid_probe_loads_kN, rigid_zero_loads_kN, static_tipping_load_N)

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
                           sag_ratio=None, witness: list | None = None,
                           **overrides) -> tuple[np.ndarray, list]:
    """Tipping loads (kN) and chart points of an operator motion at every radius.

    Rigid boom: exact from two loads per radius (F_A affine in W). Flexible: the bracketed
    search of :func:`~flexcrane_cli.charts.tipping.bracket_rounds` per radius, started at the
    rigid value × the static sag ratio, all radii in lock-step rounds. ``witness``: one dict
    per radius, filled with the validity witness of every run (load -> RunWitness)."""
    log = log or SearchLog()
    radii = np.asarray(radii_m, float)
    theta = model.geometry.theta_at_radius(radii)
    settings = [operator_settings(cfg, kind, motion_time_s, th, ramp_s, **overrides) for th in theta]
    for r, st in zip(radii, settings):  # the unloaded crane stands in every motion (docs/standing.md)
        check_unloaded(model, st, f"{motion_key(cfg, motion_time_s, kind)} at R = {r:g} m", log)
    theta_eval = model.geometry.theta_at_radius(radii * (1 + _RADIUS_INSIDE))
    rigid = _rigid_loads_kN(model, settings, radii, theta_eval, log)
    if model.rigid:
        return rigid, [None] * len(radii)
    guess = first_guess_kN(model, rigid, theta, sag_ratio)
    usable = np.isfinite(guess) & (guess > 0)
    if not usable.all():  # as dynamic_tipping_loads: the static tipping load, else the chassis weight
        static_kN = static_tipping_load_N(model, theta) / 1e3
        fallback = np.where(np.isfinite(static_kN) & (static_kN > 0), static_kN,
                            model.chassis_weight_N / 1e3)
        guess = np.where(usable, guess, fallback)
    ch = cfg.chart
    brackets = _lockstep_search(model, settings, theta_eval, guess, tolerance_kN,
                                tuple(ch.scan_factors_of_rigid), ch.fragility_fraction_of_load, log,
                                witness)
    points = [ChartPoint(r, th, *b) for r, th, b in zip(radii, theta, brackets)]
    return np.array([p.tipping_load_kN for p in points]), points


def _rigid_loads_kN(model, settings, radii, theta_eval, log: SearchLog) -> np.ndarray:
    """:func:`~flexcrane_cli.charts.tipping.rigid_tipping_loads_kN` of every radius's own
    motion, the two loads of every radius in one batch."""
    rigid = model if model.rigid else model.as_rigid()
    probes = [rigid_probe_loads_kN(rigid, [r]) for r in radii]
    rows = [replace(st, load_kN=w) for st, p in zip(settings, probes) for w in p]
    runs = simulate_rows(rigid, rows, jack_only=True)
    log.batch_done(len(rows))
    out = np.empty(len(radii))
    for i, (w1, w2) in enumerate(probes):
        (_, th, F1), (_, _, F2) = runs[2 * i], runs[2 * i + 1]
        out[i] = rigid_zero_loads_kN(th, np.array([F1, F2]), w1, w2, [theta_eval[i]])[0]
    return out


def _lockstep_search(model, settings, theta_eval, guess, tolerance_kN, scan_factors,
                     fragility_fraction, log: SearchLog, witness=None) -> list[tuple]:
    """One :func:`bracket_rounds` search per radius (its own motion and samples); per round the
    new loads of every radius are simulated together. Returns the bracket tuples; with
    ``witness`` (a dict per radius) the runs' validity witnesses go there."""
    n = len(settings)
    samples = [dict() for _ in range(n)]
    searches = [bracket_rounds([guess[i]], tolerance_kN, scan_factors, fragility_fraction,
                               samples=samples[i]) for i in range(n)]
    pending, result = {}, [None] * n

    def advance(i):
        try:
            pending[i] = next(searches[i])
        except StopIteration as stop:
            result[i] = stop.value[0]
            pending.pop(i, None)

    for i in range(n):
        advance(i)
    while pending:
        where = [(i, w) for i, loads in pending.items() for w in new_loads(loads, samples[i])]
        if where:
            runs = simulate_rows(model, [replace(settings[i], load_kN=w) for i, w in where],
                                 jack_only=True, witness=witness is not None)
            for (i, w), (_, th, FA, *wit) in zip(where, runs):
                samples[i][w] = min_reaction_beyond(th, FA[None], [theta_eval[i]])[0]
                if witness is not None:
                    witness[i][w] = wit[0]
            log.batch_done(len(where))
        for i in list(pending):
            advance(i)
    return result


def run_operator_task(task, progress=None) -> dict:
    """One chart curve (a :class:`plan.CurveTask` with ``motion`` ≠ "full"): rows + statistics.
    ``progress``: as for :func:`~flexcrane_cli.charts.chart.run_task` (one 'batch' event per
    round of the lock-step search)."""
    t0 = time.perf_counter()

    report = progress_reporter(task, progress, t0)

    report("start")
    cfg, model = task.crane.cfg, task.crane.run_model
    log = SearchLog(on_batch=lambda lg: report("batch", lg))
    radii = np.array(task.radii_m)
    witness = [dict() for _ in radii]  # the search runs' validity flags (docs/speed.md)
    loads, points = operator_tipping_loads(model, cfg, task.motion, task.motion_time_s, radii,
                                           task.tolerance_kN, task.ramp_s, log,
                                           task.crane.sag_ratio(radii), witness)
    theta = model.geometry.theta_at_radius(radii)
    settings = [operator_settings(cfg, task.motion, task.motion_time_s, th, task.ramp_s)
                for th in theta]
    self_check = self_check_radii(  # halved solver tolerances at a sample (docs/numerics.md)
        model, lambda i: settings[i], radii * (1 + _RADIUS_INSIDE),
        None if model.rigid else points, loads, task.tolerance_kN, task.label, log)
    report("validity", log)
    validity = _validity(model, settings, loads, witness, log)
    rows = []
    for i, r in enumerate(radii):
        p = points[i]
        rows.append(dict(curve="dynamic", motion=task.motion, direction=task.direction,
                         motion_time_s=task.motion_time_s, radius_m=r,
                         theta_deg=math.degrees(theta[i]), tipping_load_kN=loads[i],
                         bracket_kN=p.bracket_kN if p else 0.0,
                         fragile_plus_kN=p.fragile_plus_kN if p else np.nan,
                         fragile_minus_kN=p.fragile_minus_kN if p else np.nan,
                         validity=validity[i]))
    return dict(kind="chart", rows=rows, n_simulations=log.n_simulations, n_batches=log.n_batches,
                wall_s=time.perf_counter() - t0, label=task.label, self_check=self_check)


def _validity(model, settings, loads_kN, witness=None, log: SearchLog | None = None) -> list[str]:
    """Model-validity flags of the run at each chart load over the whole run ('ok' or the
    flags that fired); the operator motion's whole run decides its chart point. A load the
    search sampled is read from its run's witness (``witness[i]``: load -> RunWitness,
    docs/speed.md); the others run in one :func:`simulate_rows` call (``log`` counts them)."""
    witness = witness or [{} for _ in loads_kN]
    ok = [i for i, w in enumerate(loads_kN) if np.isfinite(w) and w > 0]
    known = {i for i in ok if float(loads_kN[i]) in witness[i]}
    rerun = [i for i in ok if i not in known]
    runs = simulate_rows(model, [replace(settings[i], load_kN=float(loads_kN[i])) for i in rerun],
                         validity_only=True) if rerun else []
    if log is not None:
        log.n_simulations += len(rerun)
    out = ["no tipping found"] * len(loads_kN)
    for i in known:
        fired = witness[i][float(loads_kN[i])].flags(model)
        out[i] = "ok" if not fired else "+".join(fired)
    for i, r in zip(rerun, runs):
        fired = [k for k, v in r.flags.items() if v.any()]
        out[i] = "ok" if not fired else "+".join(fired)
    return out
