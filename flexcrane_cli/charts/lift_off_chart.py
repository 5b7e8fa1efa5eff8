"""The lift-off chart and the dynamic-factor table (docs/load_cases.md §3): per chart radius the
smallest hook load that tips the crane while it is lifted off the ground, and φ = max rope
force / W over radius and load beside the dynamic factor φ2 of EN 13001-2.

EN 13001-2 (Crane safety, general design, load actions), "Hoisting an unrestrained grounded
load", Table 2: φ2 = φ2,min + β2 · v_h per hoisting class (v_h the characteristic hoisting speed
in m/s, here ``hoist.hook_speed_m_s``):

    HC1: β2 = 0.17, φ2,min = 1.05     HC2: 0.34, 1.10     HC3: 0.51, 1.15     HC4: 0.68, 1.20
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..dynamics.lift_off import Hoist, lift_off_batch, tip_compliance_m_N
from ..model.crane import CraneModel
from .tipping import rated_load_kN, static_tipping_load_N

#: EN 13001-2, Table 2: hoisting class -> (β2 in s/m, φ2,min)
EN13001_HOISTING_CLASSES = {"HC1": (0.17, 1.05), "HC2": (0.34, 1.10), "HC3": (0.51, 1.15),
                            "HC4": (0.68, 1.20)}
#: First loads of the search, as fractions of the static tipping load (the lifted load tips
#: the crane below its static tipping load: the rope force overshoots W).
FIRST_FRACTIONS = (0.45, 0.7)

LIFT_OFF_CHART_COLUMNS = ["radius_m", "theta_deg", "static_tipping_load_kN",
                          "static_sagged_tipping_load_kN", "lift_off_tipping_load_kN",
                          "bracket_kN", "phi_at_tipping_load", "lift_off_over_static",
                          "rated_load_kN", "notes"]


def en13001_phi2(hook_speed_m_s: float) -> dict[str, float]:
    """φ2 = φ2,min + β2 v_h per hoisting class (EN 13001-2, Table 2)."""
    return {hc: phi_min + beta * hook_speed_m_s
            for hc, (beta, phi_min) in EN13001_HOISTING_CLASSES.items()}


def lift_off_tipping_loads(model: CraneModel, radii_m, hoist: Hoist, tolerance_kN: float,
                           max_rounds: int = 40, log=None, step_scale: float = 1.0) -> list[dict]:
    """Per radius the bracket [lo, hi] (hi − lo ≤ ``tolerance_kN``) of the smallest hook load
    whose lift-off tips the crane (min F_A ≤ 0 during the run; :func:`lift_off_batch`).

    Every radius is searched in lock-step, one batched integration per round: first the loads
    ``FIRST_FRACTIONS`` × the static tipping load W_s; then, until a radius has a sample that
    tips and one below it that does not, ×0.6 down (or up to W_s); then regula falsi inside the
    bracket, alternating with its midpoint when the bracket did not halve (progress whatever
    min F_A does). Like the luffing chart (docs/model.md §6.4) the bracket is the one below the
    lowest sampled load that tips."""
    radii = np.asarray(radii_m, float)
    theta = model.geometry.theta_at_radius(radii)
    W_s = static_tipping_load_N(model, theta) / 1e3
    samples = [dict() for _ in radii]  # W -> (min F_A, φ)
    done = [None] * len(radii)
    width = np.full(len(radii), np.inf)
    proposals = [[w * f for f in FIRST_FRACTIONS] for w in W_s]
    for _ in range(max_rounds):
        pairs = [(i, w) for i, ws in enumerate(proposals) for w in ws if w not in samples[i]]
        if not pairs:
            break
        res = lift_off_batch(model, [radii[i] for i, _ in pairs], [w for _, w in pairs], hoist,
                             step_scale=step_scale)
        if log is not None:
            log(len(pairs))
        for (i, w), r in zip(pairs, res):
            samples[i][w] = (r.min_F_A_N, r.dynamic_factor, r.warnings)
        proposals = [[] for _ in radii]
        for i in range(len(radii)):
            if done[i] is not None:
                continue
            W = np.array(sorted(samples[i]))
            g = np.array([samples[i][w][0] for w in W])
            tips = np.flatnonzero(g <= 0)
            if not len(tips):  # nothing tips yet: up, at most to the static tipping load
                nxt = min(1.6 * W[-1], W_s[i])
                if W[-1] >= W_s[i] * (1 - 1e-12):
                    done[i] = (W[-1], math.inf)
                else:
                    proposals[i] = [nxt]
                continue
            j = int(tips[0])
            if j == 0:
                proposals[i] = [0.6 * W[0]]
                continue
            lo, hi = W[j - 1], W[j]
            if hi - lo <= tolerance_kN * (1 + 1e-9):
                done[i] = (lo, hi)
                continue
            root = lo + (hi - lo) * g[j - 1] / (g[j - 1] - g[j])
            root = min(max(root, lo + 0.05 * (hi - lo)), hi - 0.05 * (hi - lo))
            pts = [min(max(root + d, lo + 0.01 * (hi - lo)), hi - 0.01 * (hi - lo))
                   for d in (-0.45 * tolerance_kN, 0.45 * tolerance_kN)]
            if hi - lo > 0.5 * width[i]:
                pts.append(0.5 * (lo + hi))
            width[i] = hi - lo
            proposals[i] = pts
    out = []
    for i, r in enumerate(radii):
        W = np.array(sorted(samples[i]))
        if done[i] is None:  # not converged: the bracket as it stands
            g = np.array([samples[i][w][0] for w in W])
            tips = np.flatnonzero(g <= 0)
            j = int(tips[0]) if len(tips) else None
            done[i] = ((W[j - 1] if j else 0.0), W[j] if j is not None else math.inf)
        lo, hi = done[i]
        at_hi = samples[i].get(hi)
        out.append(dict(radius_m=float(r), theta_deg=math.degrees(theta[i]),
                        static_tipping_load_kN=float(W_s[i]), lo_kN=float(lo), hi_kN=float(hi),
                        phi_at_tipping_load=at_hi[1] if at_hi else math.nan,
                        warnings=at_hi[2] if at_hi else []))
    return out


def lift_off_chart(model: CraneModel, cfg, hoist: Hoist, radii_m=None, log=None,
                   step_scale: float = 1.0) -> pd.DataFrame:
    """``lift_off_chart.csv``: per chart radius the static tipping loads (closed form of the
    rigid crane; the crane at rest with its boom sagged), the lift-off tipping load (the safe
    end of its bracket), φ there and the rated load by the chart's rating basis; ``notes``: what the
    run at the bracket's upper end reported (e.g. the load touching down again), else ok."""
    from .tipping import static_tipping_load_sagged_N

    ch = cfg.chart
    radii = np.asarray(ch.radii_m if radii_m is None else radii_m, float)
    sagged = static_tipping_load_sagged_N(model, model.geometry.theta_at_radius(radii)) / 1e3
    rows = []
    for p, ws in zip(lift_off_tipping_loads(model, radii, hoist, float(ch.tolerance_kN), log=log,
                                            step_scale=step_scale), sagged):
        # the safe end of the bracket: the largest load known not to tip (docs/numerics.md)
        W = p["lo_kN"] if math.isfinite(p["hi_kN"]) else math.inf
        rows.append(dict(radius_m=p["radius_m"], theta_deg=p["theta_deg"],
                         static_tipping_load_kN=p["static_tipping_load_kN"],
                         static_sagged_tipping_load_kN=float(ws),
                         lift_off_tipping_load_kN=W, bracket_kN=p["hi_kN"] - p["lo_kN"],
                         phi_at_tipping_load=p["phi_at_tipping_load"],
                         lift_off_over_static=W / float(ws),
                         rated_load_kN=float(rated_load_kN(W, ch.safety_factor, ch.stability_percent,
                                                           ch.structural_limit_kN)),
                         notes="; ".join(p["warnings"]) or "ok"))
    return pd.DataFrame(rows, columns=LIFT_OFF_CHART_COLUMNS)


def phi_table(model: CraneModel, cfg, hoist: Hoist, radii_m=None,
              fractions=(0.25, 0.5, 1.0)) -> pd.DataFrame:
    """``phi_table.csv``: the dynamic factor φ = max rope force / W of lifting off, per chart
    radius at ``fractions`` × the static chart's rated load there, beside

    - ``phi_rigid_boom``: W (1 + v_h ω / g), ω = √(k g / W) (the rope alone on a rigid boom);
    - ``phi_series``: the same with k_eff = (1/k + c_tip)⁻¹, c_tip the boom tip's static
      compliance along gravity (the quasi-static boom in series with the rope);
    - ``phi2_HC1`` .. ``phi2_HC4``: EN 13001-2's φ2 = φ2,min + β2 v_h (Table 2)."""
    ch = cfg.chart
    radii = np.asarray(ch.radii_m if radii_m is None else radii_m, float)
    theta = model.geometry.theta_at_radius(radii)
    W_s = static_tipping_load_N(model, theta) / 1e3
    rated = np.asarray(rated_load_kN(W_s, ch.safety_factor, ch.stability_percent,
                                     ch.structural_limit_kN), float)
    R = np.repeat(radii, len(fractions))
    W = np.concatenate([r * np.asarray(fractions, float) for r in rated])
    res = lift_off_batch(model, R, W, hoist, forces=False)
    g = model.gravity
    en = en13001_phi2(hoist.hook_speed_m_s)
    rows = []
    for r, w, res_i in zip(R, W, res):
        k = res_i.rope_stiffness_N_m
        c_tip = tip_compliance_m_N(model, res_i.theta_rad)
        k_eff = 1.0 / (1.0 / k + c_tip)
        rows.append(dict(radius_m=r, load_kN=w, phi=res_i.dynamic_factor,
                         phi_rigid_boom=1 + hoist.hook_speed_m_s * math.sqrt(k * g / (w * 1e3)) / g,
                         phi_series=1 + hoist.hook_speed_m_s * math.sqrt(k_eff * g / (w * 1e3)) / g,
                         rope_stiffness_N_m=k, tip_stiffness_N_m=1.0 / c_tip if c_tip else math.inf,
                         hanging_length_m=res_i.hanging_length_m,
                         lift_time_s=res_i.lift_time_s,
                         **{f"phi2_{hc}": v for hc, v in en.items()},
                         notes="; ".join(res_i.warnings)))
    return pd.DataFrame(rows)
