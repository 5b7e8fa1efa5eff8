"""A crane that stands and a boom that stands (docs/standing.md): the physical checks made
before any work (:mod:`.preflight`, so ``validate`` and every command refuse the same cranes)
and at the start of every chart curve.

* **Backwards over the rear jack.** Equation (21) mirrored about the rear jack A: the moment
  balance of the chassis about A gives the front-jack reaction

      A·F_B = F_C (x_CG − x_A) − (x_A0 − x_A) F_A0y + (y_A0 − y_A) F_A0x
                               − (x_B0 − x_A) F_B0y + (y_B0 − y_A) F_B0x,

  (:func:`~flexcrane_cli.dynamics.forces.jack_front_eq21_mirror`), at rest with a rigid boom
  A·F_B = F_C (x_CG − x_A) + g Σ m_i (x_i − x_A) + W (x_C − x_A). The crane tips backwards
  when F_B ≤ 0. Unloaded at rest over the working range: a config error naming the chassis
  key. Unloaded over each chart motion (one run at the lightest hook load): exit 1 naming the
  motion time. At the chart loads: the ``rear_tipping`` validity flag of the run. With a
  rigid boom F_B(t; W) is affine in W (as F_A, docs/model.md §6.4), so the unloaded run and
  the run at the chart load bound F_B for every load between them.
* **The boom stands** (the buckling load factor λ_cr of the boom at rest,
  :func:`~flexcrane_cli.dynamics.modal.buckling_load_factors`): λ_cr > 1 under its own weight
  over the working range, under the hook load of ``simulate``/``modes`` (motion.hook_load_kN,
  --load), and under the static tipping load at every chart radius (the static column).
* **The hook load hangs above the ground**: the load height y_L = y_A0 + L sin θ_low − ℓ0
  (fixed during a motion, :attr:`~flexcrane_cli.model.crane.CraneModel.rope_anchor_height_m`)
  must lie above the jack contacts (points.jack_front_m y, the ground).
"""
from __future__ import annotations

import math

import numpy as np

from ..config.messages import _d, _g
from ..dynamics.modal import buckling_load_factors, buckling_load_kN
from .tipping import moving_mass_moment_kg_m, static_tipping_load_N

#: The lightest hook load of the unloaded runs (kN): the plausibility floor of a hook load
#: (config/values.py), a hook without a load.
UNLOADED_KN = 1e-3


def front_jack_reaction_at_rest_N(model, theta, load_kN: float = 0.0) -> np.ndarray:
    """F_B of the rigid crane at rest at boom angle θ with a hook load (kN) hanging vertically
    from the tip: the moment balance about the rear jack (module docstring)."""
    theta = np.atleast_1d(np.asarray(theta, float))
    geo = model.geometry
    xA = geo.jack_rear[0]
    x_tip = geo.A0[0] + geo.tip_station * np.cos(theta)
    moment = (model.chassis_weight_N * (geo.chassis_cg_x - xA)
              + model.gravity * moving_mass_moment_kg_m(model, theta, xA)
              + load_kN * 1e3 * (x_tip - xA))
    return moment / geo.arm_jacks_m


def working_angles_rad(cfg, per_deg: int = 4) -> np.ndarray:
    lo, hi = cfg.motion.working_range_deg
    return np.radians(np.linspace(lo, hi, max(2, int(math.ceil((hi - lo) * per_deg)) + 1)))


def rear_stability_problems(cfg, model) -> list[str]:
    """'chassis...: ...' when the unloaded crane at rest tips backwards over its rear jack
    anywhere in the working range (F_B ≤ 0)."""
    th = working_angles_rad(cfg)
    with np.errstate(all="ignore"):
        fb = front_jack_reaction_at_rest_N(model, th)
    if not np.all(np.isfinite(fb)):
        return []  # reported by the unloaded-moment check
    i = int(np.argmin(fb))
    if fb[i] > 0:
        return []
    c = cfg.chassis
    key, value = (("chassis.counterweight_N", c.counterweight_N) if c.counterweight_N > 0
                  else ("points.chassis_cg_x_m", cfg.points.chassis_cg_x_m))
    return [f"{key}: {_g(value)}: the unloaded crane tips backwards over its rear jack "
            f"(points.jack_rear_m) at theta = {_d(math.degrees(th[i]))} deg (front jack "
            f"reaction F_B = {_d(fb[i] / 1e3)} kN at rest); it must stand over "
            f"motion.working_range_deg: less weight behind the rear jack, or the rear jack "
            f"further back (docs/standing.md)"]


def hook_height_problems(cfg, model) -> list[str]:
    """'rope.initial_length_m: ...' when the hook load hangs at or below the ground."""
    geo = model.geometry
    ground = geo.jack_front[1]
    y_load = model.rope_anchor_height_m
    if y_load > ground:
        return []
    most = model.rope_initial_length_m + (y_load - ground)
    return [f"rope.initial_length_m: {_g(cfg.rope.initial_length_m)}: puts the hook load "
            f"{_d(ground - y_load)} m below the ground (the jack contacts, points.jack_front_m "
            f"y = {_g(ground)} m) at the lowest boom angle; the rope must be shorter than "
            f"{_d(most)} m (docs/standing.md)"]


def _steepest(cfg) -> float:
    """The boom angle of the working range where the axial compression (∝ sin θ) is largest:
    its upper end (−90° < θ < 90°)."""
    return math.radians(cfg.motion.working_range_deg[1])


def boom_weight_problems(cfg, model) -> list[str]:
    """'boom.youngs_modulus_Pa: ...' when the boom buckles under its own weight (λ_cr ≤ 1)."""
    th = _steepest(cfg)
    if not math.sin(th) > 0:
        return []
    lam = float(buckling_load_factors(model, th, 0.0)[0])
    if lam > 1.0:
        return []
    return [f"boom.youngs_modulus_Pa: {_g(cfg.boom.youngs_modulus_Pa)}: the boom buckles under "
            f"its own weight at theta = {_d(math.degrees(th))} deg (buckling load factor "
            f"{_d(lam)} <= 1); its bending stiffness (boom.youngs_modulus_Pa, boom.section, "
            f"boom.stations) must be at least {_d(1 / lam)} times larger (docs/standing.md)"]


def hook_load_problem(model, load_kN: float, theta_rad: float, key: str) -> list[str]:
    """'KEY: ...' when the boom at rest at θ buckles under the hook load (λ_cr ≤ 1)."""
    if not math.sin(theta_rad) > 0:
        return []
    lam = float(buckling_load_factors(model, theta_rad, load_kN * 1e3 / model.gravity)[0])
    if lam > 1.0:
        return []
    most = buckling_load_kN(model, theta_rad)
    return [f"{key}: {_g(load_kN)}: the boom buckles under this hook load at theta = "
            f"{_d(math.degrees(theta_rad))} deg (buckling load factor {_d(lam)} <= 1); at most "
            f"{_d(most)} kN over motion.working_range_deg (docs/standing.md)"]


def static_buckling(model, theta_R) -> tuple[np.ndarray, np.ndarray]:
    """(static tipping load kN, λ_cr of the boom at rest under it) per chart angle."""
    w_kN = static_tipping_load_N(model, theta_R) / 1e3
    with np.errstate(all="ignore"):
        lam = buckling_load_factors(model, theta_R, np.where(np.isfinite(w_kN) & (w_kN > 0),
                                                             w_kN, 0.0) * 1e3 / model.gravity)
    return w_kN, lam


def chart_buckling_problems(cfg, model) -> list[str]:
    """'chart.radii_m[i]: ...' where the boom buckles at rest before the crane tips."""
    radii = np.asarray(cfg.chart.radii_m, float)
    w_kN, lam = static_buckling(model, model.geometry.theta_at_radius(radii))
    bad = np.nonzero(np.isfinite(w_kN) & (w_kN > 0) & ~(lam > 1.0))[0]
    if not len(bad):
        return []
    i = int(bad[0])
    more = f" ({len(bad)} radii, the first shown)" if len(bad) > 1 else ""
    return [f"chart.radii_m[{i}]: {_g(cfg.chart.radii_m[i])}: the boom buckles at rest before "
            f"the crane tips{more}: buckling load factor {_d(lam[i])} <= 1 under the static "
            f"tipping load {_d(w_kN[i])} kN; the boom buckles at "
            f"{_d(buckling_load_kN(model, float(model.geometry.theta_at_radius(radii[i]))))} kN "
            f"there: a chart needs a boom that stands (a larger radius, or a stiffer boom: "
            f"boom.youngs_modulus_Pa, boom.section; docs/standing.md)"]


def static_validity(model, theta_R, max_buckling_ratio: float) -> list[str]:
    """The validity text of the static curve per chart angle: 'buckling' where 1/λ_cr of the
    boom at rest under the static tipping load exceeds validity.max_buckling_ratio."""
    _, lam = static_buckling(model, np.atleast_1d(theta_R))
    return ["buckling" if 1.0 / l > max_buckling_ratio else "ok" for l in lam]


def standing_problems(cfg, model) -> list[str]:
    """Every problem of this module found before any work (one line each, naming the key)."""
    out = rear_stability_problems(cfg, model) + hook_height_problems(cfg, model)
    weight = boom_weight_problems(cfg, model)
    if weight:
        return out + weight  # the loaded checks mean nothing for a boom that cannot stand
    th = _steepest(cfg)
    out += hook_load_problem(model, cfg.motion.hook_load_kN, th, "motion.hook_load_kN")
    return out + chart_buckling_problems(cfg, model)


# --- in a run ------------------------------------------------------------------------------
def jack_reactions_N(model, settings, loads_kN):
    """(t, θ(t), F_A, F_B (n_loads, nt)) of one batched run: d'Alembert's moments of the
    moving bodies about both jacks (equation (21) and its mirror about the rear jack)."""
    from ..dynamics.simulate import simulate_batch

    geo = model.geometry
    t, th, M = simulate_batch(model, settings, loads_kN,
                              chassis_moments_about=[geo.jack_front, geo.jack_rear])
    F = model.chassis_weight_N
    FA = (F * geo.arm_chassis_m + M[:, 0]) / geo.arm_jacks_m
    FB = (F * (geo.chassis_cg_x - geo.jack_rear[0]) - M[:, 1]) / geo.arm_jacks_m
    return t, th, FA, FB


def unloaded_run_problem(model, settings, what: str) -> str | None:
    """The unloaded crane over one motion (the lightest hook load, :data:`UNLOADED_KN`): a
    message naming the motion when it tips forwards (F_A ≤ 0) or backwards (F_B ≤ 0)
    anywhere, else None. One simulation (the moments about both jacks)."""
    from dataclasses import replace

    t, th, FA, FB = jack_reactions_N(model, replace(settings, load_kN=UNLOADED_KN), [UNLOADED_KN])
    FA, FB = FA[0], FB[0]
    for name, jack, f in (("forwards over its front jack (rear jack reaction F_A", "F_A", FA),
                          ("backwards over its rear jack (front jack reaction F_B", "F_B", FB)):
        i = int(np.argmin(f))
        if f[i] <= 0:
            return (f"{what}: the unloaded crane tips {name} = {f[i] / 1e3:.4g} kN at t = "
                    f"{t[i]:.2f} s, theta = {math.degrees(th[i]):.2f} deg): no load is safe in "
                    f"this motion; a longer motion time or ramp, or a crane that stands "
                    f"(docs/standing.md)")
    return None
