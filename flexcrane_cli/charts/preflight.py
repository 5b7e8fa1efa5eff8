"""Checks of a crane that need its model, run by ``validate`` and before any simulation.

* The unloaded crane must stand over the whole working range (docs/robustness.md, "Unloaded stability"):
  with no hook load the moment of all weights about the tipping edge (the front jack, x_B),

      M0(θ) = F_C·C − Σ m_i g (x_i(θ) − x_B) = W_tip(θ) · (x_C(θ) − x_B),

  must be positive; W_tip is :func:`~flexcrane_cli.charts.tipping.static_tipping_load_N` (docs/model.md §6.2), so a
  negative static capacity with the tip beyond the edge means the crane tips unloaded.
* The output grid of every run fits the resource bound (:func:`~flexcrane_cli.dynamics.simulate.output_times_s`).

Both need less than the full crane model: :func:`preflight_model` builds it without the modal
reduction's scipy eigensolver, so ``crane-chart validate`` starts fast (docs/speed.md,
Start-up).
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..config.checks import _check_footprint
from ..config.messages import ConfigError, _d, _g
from .slewing import footprint_from_config, support_edges
from ..model.lowest_mode import first_modes
from ..model.crane import CraneModel, build_model, reduce_boom
from ..dynamics.simulate import output_times_s, settings_from_config
from .tipping import static_tipping_load_N

#: Boom angles checked per degree of the working range (the moment is smooth in θ).
ANGLES_PER_DEG = 4


def preflight_model(cfg) -> CraneModel:
    """The model the preflight checks need: :func:`model.build_model`'s rigid bodies, geometry
    and boom mass cloud (all that the unloaded moment uses), and for a flexible boom the first
    mode of each family of the reduced set (:func:`lowest_mode.first_modes`), which has the
    reduced set's lowest frequency and so gives every run the same output grid. Not a model
    to simulate with: the other modes are missing."""
    model = build_model(cfg, rigid=True)
    if cfg.boom.rigid:
        return model
    m, fe = cfg.boom.modes, model.boom.fe
    modes = first_modes(fe, {"axial": m.axial, "bending_foot_span": m.bending_foot_span,
                             "bending_tip_span": m.bending_tip_span})
    return replace(model, boom=reduce_boom(fe, modes, cfg.boom.damping_ratio), rigid=False)


def unloaded_moment_Nm(model, theta) -> np.ndarray:
    """M0(θ): restoring moment of the unloaded crane about the front jack (N m, > 0 stands)."""
    theta = np.atleast_1d(np.asarray(theta, float))
    geo = model.geometry
    x_tip = geo.A0[0] + geo.tip_station * np.cos(theta)
    return static_tipping_load_N(model, theta) * (x_tip - geo.jack_front[0])


def unloaded_stability_problems(cfg, model) -> list[str]:
    """'chassis.weight_N: ...' when the unloaded crane tips anywhere in the working range."""
    lo, hi = cfg.motion.working_range_deg
    deg = np.linspace(lo, hi, max(2, int(math.ceil((hi - lo) * ANGLES_PER_DEG)) + 1))
    with np.errstate(all="ignore"):
        m0 = unloaded_moment_Nm(model, np.radians(deg))
    if not np.all(np.isfinite(m0)):
        return [f"chassis.weight_N: {_g(cfg.chassis.weight_N)}: the moment of the unloaded crane "
                f"about the front jack cannot be evaluated (non-finite); check the masses and "
                f"points of the crane"]
    i = int(np.argmin(m0))
    if m0[i] > 0:
        return []
    arm = model.geometry.arm_chassis_m
    need = (cfg.chassis.weight_N * arm - m0[i]) / arm if arm > 0 else math.inf
    return [f"chassis.weight_N: {_g(cfg.chassis.weight_N)}: the unloaded crane tips over its "
            f"front jack (points.jack_front_m) at theta = {_d(deg[i])} deg (restoring moment "
            f"{_d(m0[i] / 1e3)} kN m); it must stand over motion.working_range_deg: a chassis "
            f"weight above {_d(need)} N, or the front jack further out"]


def preflight_problems(cfg, model, motion: str | None = None) -> list[str]:
    """Every problem found before any simulation, one line each naming the key: an unloaded
    crane that tips (forwards here, backwards in :mod:`.standing`), a boom that buckles or a
    hook load below the ground (:func:`.standing.standing_problems`), numerical settings
    beyond what was verified (:func:`.numerics.numerics_problems`), a motion time whose output
    grid exceeds the resource bound for the full-range motion or, at the smallest and largest
    chart radius, an operator motion of the chart (``motion``: as for
    :func:`coverage.chart_definitions`; its dwell adds to the run), the footprint's weights.
    ``validate``, ``sweep`` and the Python front door (every command) run exactly these."""
    from .coverage import chart_definitions
    from .numerics import numerics_problems
    from .standing import standing_problems

    problems = unloaded_stability_problems(cfg, model)
    if not problems:
        problems = standing_problems(cfg, model)
    if not problems:  # the chart tolerance is scaled by the loads of a crane that stands
        problems = numerics_problems(cfg, model)
    radii = np.array([min(cfg.chart.radii_m), max(cfg.chart.radii_m)], float)
    for i, T in enumerate(cfg.motion.times_s):
        runs = [(settings_from_config(cfg, motion_time_s=float(T)), f"motion.times_s[{i}]")]
        for kind in sorted(set(chart_definitions(cfg, motion)) - {"full"}):
            runs += [(settings_from_config(cfg, motion_time_s=float(T), motion_kind=kind,
                                           theta_chart_rad=float(th)),
                      f"motion.times_s[{i}] ({kind} at R = {r:g} m, its run with the dwell)")
                     for r, th in zip(radii, model.geometry.theta_at_radius(radii))]
        for st, key in runs:
            try:
                output_times_s(model, st, key=key)
            except ConfigError as exc:
                problems.extend(exc.problems)
                break
    if not problems:  # the slewing data (docs/slewing.md), once the crane stands
        problems.extend(footprint_problems(cfg))
    return problems


def preflight(cfg, model, motion: str | None = None) -> None:
    """Raise ConfigError with :func:`preflight_problems`, if any."""
    problems = preflight_problems(cfg, model, motion)
    if problems:
        raise ConfigError(problems)


def footprint_problems(cfg) -> list[str]:
    """Weights and positions of a (convex) footprint: the carrier keeps a positive weight, the
    slew axis and the carrier's centre lie inside the jacks. Run before any work with the
    other preflight checks, after the unloaded-stability check."""
    f, c = cfg.footprint, cfg.chassis
    if f is None or _check_footprint(cfg):  # not convex: reported by the config's checks
        return []
    if not f.superstructure_weight_N < c.weight_N:
        return [f"footprint.superstructure_weight_N: {_g(f.superstructure_weight_N)}: must be "
                f"less than chassis.weight_N = {_g(c.weight_N)} N (the carrier keeps the rest)"]
    with np.errstate(all="ignore"):  # absurd coordinates are reported below, not warned about
        fp = footprint_from_config(cfg)
        edges = support_edges(fp.jacks_xy_m)
    out = []
    for what, key, xy in (("the slew axis", "footprint.slew_axis_y_m", fp.slew_axis_xy_m),
                          ("the carrier's centre", "footprint.superstructure_cg_x_m",
                           fp.carrier_cg_xy_m)):
        with np.errstate(all="ignore"):
            outside = ((np.asarray(xy) - edges.point_m) * edges.normal).sum(-1)
        if not (np.isfinite(outside).all() and outside.max() < 0):
            out.append(f"{key}: puts {what} at ({_d(xy[0])}, {_d(xy[1])}) m, outside the "
                       f"jacks' polygon")
    return out
