"""Numerical settings a chart can trust (docs/numerics.md): the chart tolerance bounded by the
crane's own loads (before any work), and the self-check of every chart curve.

* ``chart.tolerance_kN`` (and ``--tolerance-kN``) must lie within TOLERANCE_FRACTION of the
  smallest static tipping load of the chart radii: a bracket wider than 1 % of the loads
  charted is not a chart point, and one finer than the solver resolves is noise (the
  solver's own bounds are config checks, ``config.values.NUMERICAL_BOUNDS``).
* **Self-check** (:func:`check_brackets`, :func:`check_exact`): after the search of a curve,
  a sample of its points (SELF_CHECK_POINTS, spread over the radii) is re-run at the published
  bracket's two loads with ``solver.rtol`` and ``solver.atol`` halved. Where the halved run's
  g_R still falls through zero inside the bracket, its tipping load lies in [lo, hi], within
  the chart tolerance of the published safe end lo; otherwise the secant through the two
  halved samples estimates where it crosses. A shift beyond ``chart.tolerance_kN`` is a
  SimulationError (exit 1) naming the settings. Rigid curves (exact from two loads) are
  recomputed whole at the halved tolerances.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from ..config.messages import _d, _g
from .tipping import static_tipping_load_N

#: Allowed chart.tolerance_kN as fractions of the smallest static tipping load of the chart.
TOLERANCE_FRACTION = (1e-5, 0.01)
#: Chart points per curve re-run by the self-check (first, middle and last radius).
SELF_CHECK_POINTS = 3


def numerics_problems(cfg, model, key: str = "chart.tolerance_kN") -> list[str]:
    """'chart.tolerance_kN: ...' when the chart tolerance is out of scale with the crane's
    loads (TOLERANCE_FRACTION of the smallest finite static tipping load of the radii)."""
    radii = np.asarray(cfg.chart.radii_m, float)
    with np.errstate(all="ignore"):
        w = static_tipping_load_N(model, model.geometry.theta_at_radius(radii)) / 1e3
    ok = np.isfinite(w) & (w > 0)
    if not ok.any():
        return []  # a crane without capacity: reported by the stability checks
    i = int(np.argmin(np.where(ok, w, np.inf)))
    lo, hi = (f * w[i] for f in TOLERANCE_FRACTION)
    tol = cfg.chart.tolerance_kN
    if lo <= tol <= hi:
        return []
    return [f"{key}: {_g(tol)}: must lie between {_d(lo)} and {_d(hi)} kN, "
            f"{TOLERANCE_FRACTION[0]:g} to {TOLERANCE_FRACTION[1]:.0%} of the smallest static "
            f"tipping load of the chart ({_d(w[i])} kN at {_g(float(radii[i]))} m): a wider "
            f"bracket is not a chart point, a finer one is below what the solver resolves "
            f"(docs/numerics.md)"]


def halved(settings):
    """The run settings with solver.rtol and solver.atol halved (the self-check's)."""
    return replace(settings, rtol=0.5 * settings.rtol, atol=0.5 * settings.atol)


def sample(n: int, k: int = SELF_CHECK_POINTS) -> list[int]:
    """Indices of the sampled points: k spread evenly over n (first and last included)."""
    return sorted({int(round(x)) for x in np.linspace(0, n - 1, min(k, n))}) if n else []


def root_shift_kN(lo: float, hi: float, g_lo: float, g_hi: float) -> float:
    """Where g (sampled at the bracket's ends) crosses zero, measured from lo (kN): in
    [0, hi − lo] when it still falls through zero in the bracket, else the secant's root
    (inf when g does not fall with the load across the bracket)."""
    if g_lo > 0 >= g_hi:
        return float(np.clip(lo + (hi - lo) * g_lo / (g_lo - g_hi), lo, hi) - lo)
    slope = (g_lo - g_hi) / (hi - lo) if hi > lo else 0.0
    return float(g_lo / slope) if slope > 0 else math.inf


def _fail(settings, tolerance_kN, what: str, shift: float) -> None:
    from ..dynamics.simulate import SimulationError

    raise SimulationError(
        f"solver.rtol = {settings.rtol:g}, solver.atol = {settings.atol:g}: the chart is not "
        f"converged in the solver settings: halving them moves the tipping load {what} by "
        f"{shift:.3g} kN, more than chart.tolerance_kN = {tolerance_kN:g} kN; use a smaller "
        f"solver.rtol and solver.atol (or a larger chart.tolerance_kN; docs/numerics.md)")


def check_brackets(g_half, points, columns, tolerance_kN: float, settings, names, log=None) -> dict:
    """The self-check of searched points: ``g_half(loads) -> (n_loads, n_columns)`` is the
    deciding reaction at the halved tolerances; ``points`` the chart points (brackets) of the
    columns ``columns`` (the sample); ``names[i]`` says which point column i is."""
    t0 = time.perf_counter()
    pts = [(i, points[i]) for i in columns if np.isfinite(points[i].hi_kN) and points[i].lo_kN > 0]
    if not pts:
        return dict(n_simulations=0, largest_shift_kN=0.0, wall_s=0.0)
    loads = sorted({float(w) for _, p in pts for w in (p.lo_kN, p.hi_kN)})
    g = np.asarray(g_half(loads), float)
    if log is not None:
        log.batch_done(len(loads))
    worst = 0.0
    for i, p in pts:
        g_lo, g_hi = g[loads.index(float(p.lo_kN)), i], g[loads.index(float(p.hi_kN)), i]
        shift = root_shift_kN(p.lo_kN, p.hi_kN, g_lo, g_hi)
        if not abs(shift) <= tolerance_kN * (1 + 1e-9):
            _fail(settings, tolerance_kN, names[i], abs(shift))
        worst = max(worst, abs(shift))
    return dict(n_simulations=len(loads), largest_shift_kN=worst, wall_s=time.perf_counter() - t0)


def check_exact(recompute, loads_kN, tolerance_kN: float, settings, names, n_simulations: int,
                log=None) -> dict:
    """The self-check of exact (rigid) points: ``recompute()`` gives them again at the halved
    tolerances; each must agree within the chart tolerance."""
    t0 = time.perf_counter()
    again = np.asarray(recompute(), float)
    if log is not None:
        log.n_simulations += n_simulations
        log.n_batches += 1
    loads = np.asarray(loads_kN, float)
    both = np.isfinite(loads) & np.isfinite(again)
    diff = np.where(both, np.abs(again - loads), 0.0)
    diff = np.where(np.isfinite(loads) != np.isfinite(again), np.inf, diff)
    i = int(np.argmax(diff)) if len(diff) else 0
    if len(diff) and not diff[i] <= tolerance_kN * (1 + 1e-9):
        _fail(settings, tolerance_kN, names[i], float(diff[i]))
    return dict(n_simulations=n_simulations, largest_shift_kN=float(diff.max()) if len(diff) else 0.0,
                wall_s=time.perf_counter() - t0)


def check_converged(points, tolerance_kN: float, names) -> None:
    """A searched point whose bracket is still wider than the chart tolerance (the search ran
    out of rounds) is never published: SimulationError naming the point."""
    from ..dynamics.simulate import SimulationError

    for p, name in zip(points, names):
        if np.isfinite(p.hi_kN) and p.bracket_kN > tolerance_kN * (1 + 1e-9):
            raise SimulationError(
                f"the tipping load {name} did not converge: its bracket [{p.lo_kN:.6g}, "
                f"{p.hi_kN:.6g}] kN is wider than chart.tolerance_kN = {tolerance_kN:g} kN after "
                f"the search's rounds; a larger chart.tolerance_kN or smaller solver.rtol "
                f"(docs/numerics.md)")


# --- the checks of one chart curve ----------------------------------------------------------
def motion_key(cfg, motion_time_s: float, what: str) -> str:
    """'motion.times_s[i] = T s (what)': the config key of a chart motion, for messages."""
    i = next((k for k, t in enumerate(cfg.motion.times_s)
              if math.isclose(t, motion_time_s, rel_tol=1e-9)), None)
    key = f"motion.times_s[{i}]" if i is not None else "motion time"
    return f"{key} = {motion_time_s:g} s ({what})"


def check_unloaded(model, settings, key: str, log=None) -> None:
    """The unloaded crane stands over the motion (:func:`.standing.unloaded_run_problem`),
    else SimulationError naming the motion: run first, before the curve's search."""
    from ..dynamics.simulate import SimulationError
    from .standing import unloaded_run_problem

    problem = unloaded_run_problem(model, settings, key)
    if log is not None:
        log.batch_done(1)
    if problem:
        raise SimulationError(problem)


def self_check_planar(model, settings, radii_m, points, loads_kN, tolerance_kN: float,
                      label: str, log=None) -> dict:
    """The self-check of a full-range curve: rigid (``points`` None) recomputed exactly from
    two loads, flexible a sample of brackets (:func:`check_brackets`)."""
    from .tipping import _jack_reactions, min_reaction_beyond, rigid_tipping_loads_kN

    radii = np.asarray(radii_m, float)
    names = [f"at R = {r:g} m ({label})" for r in radii]
    check_loads_stand(model, radii, loads_kN, names)
    half = halved(settings)
    if points is None:
        return check_exact(lambda: rigid_tipping_loads_kN(model, half, radii), loads_kN,
                           tolerance_kN, settings, names, 2, log)
    check_converged(points, tolerance_kN, names)
    theta_R = model.geometry.theta_at_radius(radii)

    def g_half(loads):
        return min_reaction_beyond(*_jack_reactions(model, half, loads), theta_R)

    return check_brackets(g_half, points, sample(len(points)), tolerance_kN, settings, names, log)


def self_check_radii(model, settings_of, radii_eval_m, points, loads_kN, tolerance_kN: float,
                     label: str, log=None) -> dict:
    """The self-check of a curve whose radii each have their own motion (operator motions):
    at the sampled radii, ``settings_of(i)`` gives the run settings of radius i and
    ``radii_eval_m[i]`` the radius its criterion is evaluated at."""
    from .tipping import _jack_reactions, min_reaction_beyond, rigid_tipping_loads_kN

    radii = np.asarray(radii_eval_m, float)
    names = [f"at R = {r:.6g} m ({label})" for r in radii]
    check_loads_stand(model, radii, loads_kN, names)
    if points is not None:
        check_converged([p for p in points if p is not None], tolerance_kN,
                        [n for n, p in zip(names, points) if p is not None])
    total, worst, wall = 0, 0.0, 0.0
    for i in sample(len(radii)):
        st = settings_of(i)
        half = halved(st)
        r = radii[i:i + 1]
        if points is None or points[i] is None:
            res = check_exact(lambda: rigid_tipping_loads_kN(model, half, r), [loads_kN[i]],
                              tolerance_kN, st, [names[i]], 2, log)
        else:
            th = model.geometry.theta_at_radius(r)
            res = check_brackets(lambda w: min_reaction_beyond(*_jack_reactions(model, half, w), th),
                                 [points[i]], [0], tolerance_kN, st, [names[i]], log)
        total += res["n_simulations"]
        worst = max(worst, res["largest_shift_kN"])
        wall += res["wall_s"]
    return dict(n_simulations=total, largest_shift_kN=worst, wall_s=wall)


def check_loads_stand(model, radii_m, loads_kN, names) -> None:
    """Every published chart load is one the boom holds at rest at its radius (λ_cr > 1,
    docs/standing.md): a dynamic tipping load above the boom's buckling load is no chart
    point (SimulationError naming it). The static column is checked before any work."""
    from ..dynamics.modal import buckling_load_factors
    from ..dynamics.simulate import SimulationError

    radii = np.asarray(radii_m, float)
    loads = np.asarray(loads_kN, float)
    ok = np.isfinite(loads) & (loads > 0)
    if not ok.any():
        return
    lam = buckling_load_factors(model, model.geometry.theta_at_radius(radii[ok]),
                                loads[ok] * 1e3 / model.gravity)
    bad = np.nonzero(~(lam > 1.0))[0]
    if len(bad):
        i = int(np.flatnonzero(ok)[bad[0]])
        raise SimulationError(
            f"the tipping load {names[i]} is {loads[i]:.6g} kN, but the boom buckles at rest under "
            f"it (buckling load factor {lam[bad[0]]:.4g} <= 1): no chart point; a stiffer boom "
            f"(boom.youngs_modulus_Pa, boom.section) or other chart.radii_m (docs/standing.md)")
