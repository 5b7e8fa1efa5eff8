"""A second integration of the lift-off (test helper, not collected): scipy's adaptive Radau IIA
with exact event location (``solve_ivp`` events for the lift-off, T = W, and the landing, z = 0)
on the product's right-hand side :class:`flexcrane_cli.dynamics.lift_off.LiftOffEquations`.

The product integrates with a fixed-step RK4 and finds the events by linear interpolation inside
a step (:func:`flexcrane_cli.dynamics.lift_off.lift_off_batch`); this checks that integration
(the step, the event handling, the sampled peak), not the equations: those are checked against
the closed forms (rigid boom, tip compliance in series) in tests/test_lift_off.py."""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from flexcrane_cli.dynamics.lift_off import LIFT_OFF_PERIODS, LiftOffEquations


def radau_lift_off(model, radius_m, load_kN, hoist, rtol=1e-8, atol=1e-11,
                   periods=LIFT_OFF_PERIODS):
    """(φ = max T / W, time of the first lift-off) of one lift-off."""
    theta = float(model.geometry.theta_at_radius(radius_m))
    eq = LiftOffEquations(model, theta, load_kN, hoist)
    n = eq.n
    T1, T_rope = eq.lowest_period_s()
    t_end = 4.0 * eq.W / (eq.stiffness() * hoist.hook_speed_m_s) + 10 * T1
    x = np.zeros(2 * (n + 1))
    x[:n] = eq.eta0
    t0, lift, best = 0.0, math.nan, 0.0
    for _ in range(20):
        if eq.on_ground:
            def event(t, y):
                return eq.tension(t, y) - eq.W
            event.direction = 1
        else:
            t_phase = t0

            def event(t, y, t_phase=t_phase):
                return y[n] if t > t_phase + 1e-9 else 1.0
            event.direction = -1
        event.terminal = True
        sol = solve_ivp(eq.rhs, (t0, t_end), x, method="Radau", rtol=rtol, atol=atol,
                        events=event, dense_output=True, max_step=T_rope / 4)
        ts = np.linspace(t0, sol.t[-1], 2000)
        Ts = np.array([eq.tension(s, sol.sol(s)) for s in ts])
        i = int(np.argmax(Ts))
        lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
        if hi > lo:
            r = minimize_scalar(lambda s: -eq.tension(s, sol.sol(s)), bounds=(lo, hi),
                                method="bounded", options=dict(xatol=1e-10))
            best = max(best, -float(r.fun), float(Ts[i]))
        if sol.status != 1:
            break
        te, ye = sol.t_events[0][0], sol.y_events[0][0].copy()
        if eq.on_ground:
            lift = te if math.isnan(lift) else lift
            t_end = te + periods * T1
            eq.on_ground = False
        else:
            ye[n], ye[2 * n + 1] = 0.0, 0.0
            eq.on_ground = True
        x, t0 = ye, te
    return best / eq.W, lift
