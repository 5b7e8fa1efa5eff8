"""Lifting the load off the ground (``crane-chart simulate --motion lift_off``,
docs/load_cases.md §3).

The boom is at rest at the boom angle θ_R of a radius R, in static equilibrium under its own
weight (θ̇ = θ̈ = 0: only the modal coordinates η move). The load W = m g rests on the ground
below the tip, at the load height of the luffing model (docs/model.md §4). At t = 0 the slack
is out of the rope (tension 0) and the hook rises at the hoisting speed v_h. The n falls of the
hoist rope between boom head and hook block, each of axial stiffness EA over the hanging
length ℓ_0 (tip to load when the rope becomes taut), form a spring k = n EA / ℓ_0; its stretch is

    δ = (h_C(η) − h_C(η_0)) − z + v_h t,     T = k max(δ, 0).

k is held at its value for ℓ_0: over the run the hook rises v_h × (about a second), a few % of
ℓ_0; with k growing as the rope shortens, the undamped rope's later peaks would grow as √k,
an effect of the missing rope damping rather than of the lift (docs/load_cases.md §3).

h_C the tip's height along gravity (h = y cos α − x sin α on a tilted stand) and z the load's
height above the ground. The rope hangs along gravity (no swing: the tip moves far less than
the rope is long) and pulls the tip down along it. Equations (the boom's terms of
:func:`~flexcrane_cli.dynamics.equations._second_order_operator` at θ̇ = θ̈ = 0; linear or
second order as configured):

    A₁₁(η) η̈ = f_η(η, η̇) − T B_Cᵀ Ŷ¹,        Ŷ¹ = (sin(θ − α), cos(θ − α)),
    load on the ground while T < W (z = ż = 0);  then  m z̈ = T − W.

The load leaves the ground when T = W; it lands again if z returns to 0 (inelastic, the ground
holds it until T = W again). Outputs: the rope force, the dynamic factor φ = max T / W, and F_A
(eq. 21 and d'Alembert about the tipping edge: the rope force is the only load on the crane,
the ground carries the rest of W).

Integration (:func:`lift_off_batch`): the classical 4th-order Runge–Kutta method with a fixed
step, many (radius, load) pairs at once (vectorised); the step is the smaller of the period of
the load on the rope and tip in series / :data:`STEPS_PER_ROPE_PERIOD` and :data:`STABLE_STEP` / |λ|_max of the
linearised crane (well inside RK4's stability limit 2√2 on the imaginary axis); a lift-off or landing inside a step is found
by linear interpolation and the step split there. The tests compare it with scipy's adaptive
Radau with exact event location (tests/references/lift_off_radau.py) and with the closed form.

Rigid boom: T rises as k v_h t until T = W, then the load oscillates on the rope:
T_max = W (1 + v_h ω / g), ω = √(k g / W) (the tests check it). A flexible boom adds the tip's
compliance in series with the rope (k_eff = (1/k + c_tip)⁻¹) and its own modes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..model.crane import CraneModel
from .equations import _second_order_operator, static_equilibrium
from .forces import (MassPoints, boom_points, bracket_points, cylinder_points, jack_rear_dalembert,
                     jack_rear_eq21, joint_forces, _stack)
from ..geometry.linkage import rot

#: The run lasts this many periods of the lowest mode of the lifted crane after the load
#: leaves the ground (the rope force's peak comes within 1.5 periods; docs §3).
LIFT_OFF_PERIODS = 2.0
#: Fixed steps per period of the load on the rope and the boom tip in series (the rope force's
#: peak is sampled at this rate; the stability limit of the boom's stiff modes may ask for more).
STEPS_PER_ROPE_PERIOD = 200
#: The step's |λ|_max dt (RK4 is stable to 2√2 on the imaginary axis; at 2 a load that touches
#: down again is off by 0.3 % in φ, at 1 by 1e-4: tests/test_lift_off.py).
STABLE_STEP = 1.0


class LiftOffError(RuntimeError):
    """A lift-off that cannot be computed as asked (the message says what to change)."""


@dataclass(frozen=True)
class Hoist:
    """The hoist of a lift-off: hook speed v_h, E·A of one fall, falls n."""

    hook_speed_m_s: float
    rope_axial_stiffness_N: float
    parts_of_line: int

    @classmethod
    def from_config(cls, cfg) -> "Hoist":
        h = cfg.hoist
        return cls(float(h.hook_speed_m_s), float(h.rope_axial_stiffness_N), int(h.parts_of_line))


@dataclass
class LiftOffResult:
    """Time history of one lift-off (SI units)."""

    radius_m: float
    theta_rad: float
    load_kN: float
    hoist: Hoist
    t: np.ndarray
    rope_force_N: np.ndarray
    load_height_m: np.ndarray
    on_ground: np.ndarray  # bool per step
    eta: np.ndarray  # (nt, n)
    tip_height_change_m: np.ndarray  # h_C − h_C(η_0)
    F_A_N: np.ndarray  # eq. (21)
    F_A_dalembert_N: np.ndarray
    hanging_length_m: float
    rope_stiffness_N_m: float  # k at t = 0
    lift_time_s: float  # nan: the load never left the ground
    peak_rope_force_N: float  # refined on the dense output
    min_F_A_N: float
    lowest_period_s: float
    n_rhs: int = 0
    warnings: list = field(default_factory=list)

    @property
    def dynamic_factor(self) -> float:
        """φ = max rope force / W."""
        return self.peak_rope_force_N / (self.load_kN * 1e3)

    @property
    def tips(self) -> bool:
        return self.min_F_A_N <= 0.0

    def to_dataframe(self, node_stations_m=None):
        import pandas as pd

        cols = dict(t_s=self.t, rope_force_N=self.rope_force_N, load_height_m=self.load_height_m,
                    on_ground=self.on_ground.astype(int),
                    tip_height_change_m=self.tip_height_change_m, F_A_N=self.F_A_N,
                    F_A_dalembert_N=self.F_A_dalembert_N)
        for k in range(self.eta.shape[1]):
            cols[f"eta{k + 1}"] = self.eta[:, k]
        return pd.DataFrame(cols)


class LiftOffEquations:
    """Right-hand side of the lift-off (module docstring) for one load and one boom angle."""

    def __init__(self, model: CraneModel, theta: float, load_kN: float, hoist: Hoist):
        self.model, self.theta, self.hoist = model, float(theta), hoist
        b = model.boom
        self.n = b.n_modes
        self.g = model.gravity
        self.W = load_kN * 1e3
        self.m = self.W / self.g
        thw = self.theta - model.load_case.tilt_rad
        self.sw, self.cw = math.sin(thw), math.cos(thw)  # Ŷ¹
        self.eta0 = static_equilibrium(model, self.theta, 0.0, wind_factor=0.0)[0]
        if self.n:
            self.op = _second_order_operator(b, model.geometry.tip_station)
            self.phi_tip = b.phi_tip
        self.h0 = self.tip_height(self.eta0)
        self.ell0 = self.h0 + model.foot_height_m - model.rope_anchor_height_m
        if not self.ell0 > 0:
            raise LiftOffError(f"the tip is {self.ell0:.2f} m above the load at this radius: no rope "
                               f"to hoist (rope.initial_length_m sets the load height)")
        self.on_ground = True
        self.n_eval = 0

    def _boom_terms(self, eta, etad):
        """f_η, A₁₁, the tip's n¹ position and B_Cᵀ Ŷ¹ at θ̇ = θ̈ = 0."""
        n = self.n
        v = np.empty(2 * n + 1)
        v[:n], v[n:2 * n], v[2 * n] = eta, etad, 1.0
        Y = self.op(v)
        f = Y[:n] + self.g * self.sw * Y[4 * n:5 * n] + self.g * self.cw * Y[5 * n:6 * n]
        o = 6 * n
        A = Y[o:o + n * n].reshape(n, n)
        o += n * n
        bx = self.phi_tip[0] - Y[o:o + n]
        qCx, qCy = Y[o + n], Y[o + n + 1]
        return f, A, (qCx, qCy), bx * self.sw + self.phi_tip[1] * self.cw

    def tip_height(self, eta) -> float:
        """Height of the tip above A0 along gravity: q_C¹ · Ŷ¹."""
        if not self.n:
            return self.model.geometry.tip_station * self.sw
        _, _, (qx, qy), _ = self._boom_terms(eta, np.zeros(self.n))
        return qx * self.sw + qy * self.cw

    def stiffness(self, t=0.0) -> float:
        """k = n EA / ℓ_0 (held over the run: module docstring)."""
        h = self.hoist
        return h.parts_of_line * h.rope_axial_stiffness_N / self.ell0

    def tension(self, t, x) -> float:
        n = self.n
        dh = (self.tip_height(x[:n]) - self.h0) if n else 0.0
        d = dh - x[n] + self.hoist.hook_speed_m_s * t
        return self.stiffness(t) * max(d, 0.0)

    def rhs(self, t, x):
        self.n_eval += 1
        n = self.n
        out = np.empty_like(x)
        out[:n + 1] = x[n + 1:]
        if n:
            eta, etad = x[:n], x[n + 1:2 * n + 1]
            f, A, (qx, qy), by = self._boom_terms(eta, etad)
            d = qx * self.sw + qy * self.cw - self.h0 - x[n] + self.hoist.hook_speed_m_s * t
        else:
            d = -x[n] + self.hoist.hook_speed_m_s * t
        T = self.stiffness(t) * max(d, 0.0)
        if n:
            out[n + 1:2 * n + 1] = np.linalg.solve(A, f - T * by)
        out[2 * n + 1] = 0.0 if self.on_ground else (T - self.W) / self.m
        if self.on_ground:
            out[n] = 0.0
        return out

    def lowest_period_s(self) -> tuple[float, float]:
        """Periods (s) of the lowest mode of the lifted crane (boom + load on the rope, linear
        about the boom's static state, k at t = 0) and of the load on the rope alone."""
        return self._linearised()[:2]

    def fastest_rate(self) -> float:
        """|λ|_max of the linearised first-order system (boom damping included; both phases)."""
        return self._linearised()[2]

    def _linearised(self):
        k = self.stiffness(0.0)
        rope = 2 * math.pi / math.sqrt(k / self.m)
        if not self.n:
            return rope, rope, math.sqrt(k / self.m)
        b = self.model.boom
        c = self.phi_tip.T @ np.array([self.sw, self.cw])
        n = self.n
        K = np.zeros((n + 1, n + 1))
        K[:n, :n] = b.stiffness_modal + k * np.outer(c, c)
        K[:n, n] = K[n, :n] = -k * c
        K[n, n] = k
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = b.mass_modal
        M[n, n] = self.m
        from scipy.linalg import eigh

        w2 = eigh(K, M, eigvals_only=True)
        rate = 0.0
        for Kp in (K[:n, :n], K):  # on the ground (the load held) and in the air
            m_ = Kp.shape[0]
            Mi = np.linalg.inv(M[:m_, :m_])
            Dp = np.zeros((m_, m_))
            Dp[:n, :n] = b.damping_modal
            first = np.block([[np.zeros((m_, m_)), np.eye(m_)], [-Mi @ Kp, -Mi @ Dp]])
            rate = max(rate, float(np.abs(np.linalg.eigvals(first)).max()))
        return 2 * math.pi / math.sqrt(max(w2.min(), 1e-300)), rope, rate


class _Batch:
    """Many lift-offs (one per (boom angle, load) pair) integrated together: the equations of
    :class:`LiftOffEquations`, vectorised over the members."""

    def __init__(self, eqs: list[LiftOffEquations]):
        e0 = eqs[0]
        self.model, self.n, self.g = e0.model, e0.n, e0.g
        self.v_h = e0.hoist.hook_speed_m_s
        self.op = getattr(e0, "op", None)
        self.phi_tip = getattr(e0, "phi_tip", None)
        arr = lambda name: np.array([getattr(e, name) for e in eqs], float)  # noqa: E731
        self.sw, self.cw, self.h0, self.W, self.m = (arr(k) for k in ("sw", "cw", "h0", "W", "m"))
        self.k = np.array([e.stiffness() for e in eqs])
        self.L = e0.model.geometry.tip_station
        self.ground = np.ones(len(eqs), bool)
        self.n_eval = 0

    def deriv(self, t, x, idx):
        """ẋ of the members ``idx`` (rows of x) at time t, and their rope force T."""
        self.n_eval += 1
        n = self.n
        sw, cw = self.sw[idx], self.cw[idx]
        out = np.empty_like(x)
        out[:, :n + 1] = x[:, n + 1:]
        z = x[:, n]
        if n:
            v = np.empty((len(idx), 2 * n + 1))
            v[:, :n], v[:, n:2 * n], v[:, 2 * n] = x[:, :n], x[:, n + 1:2 * n + 1], 1.0
            Y = self.op(v)
            f = (Y[:, :n] + (self.g * sw)[:, None] * Y[:, 4 * n:5 * n]
                 + (self.g * cw)[:, None] * Y[:, 5 * n:6 * n])
            o = 6 * n
            A = Y[:, o:o + n * n].reshape(-1, n, n)
            o += n * n
            bx = self.phi_tip[0] - Y[:, o:o + n]
            h = Y[:, o + n] * sw + Y[:, o + n + 1] * cw
        else:
            h = self.L * sw
        T = self.k[idx] * np.maximum(h - self.h0[idx] - z + self.v_h * t, 0.0)
        if n:
            by = bx * sw[:, None] + self.phi_tip[1] * cw[:, None]
            out[:, n + 1:2 * n + 1] = np.linalg.solve(A, (f - T[:, None] * by)[..., None])[..., 0]
        ground = self.ground[idx]
        out[:, 2 * n + 1] = np.where(ground, 0.0, (T - self.W[idx]) / self.m[idx])
        out[ground, n] = 0.0
        return out, T

    def step(self, t, x, dt, idx):
        """One RK4 step of the members ``idx`` (t and dt scalars or per member)."""
        d = np.broadcast_to(np.asarray(dt, float), (len(idx),))[:, None]
        k1, _ = self.deriv(t, x, idx)
        tt = t + 0.5 * d[:, 0]
        k2, _ = self.deriv(tt, x + 0.5 * d * k1, idx)
        k3, _ = self.deriv(tt, x + 0.5 * d * k2, idx)
        k4, _ = self.deriv(t + d[:, 0], x + d * k3, idx)
        return x + d / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def lift_off_batch(model: CraneModel, radii_m, loads_kN, hoist: Hoist,
                   steps_per_rope_period: int = STEPS_PER_ROPE_PERIOD,
                   periods: float = LIFT_OFF_PERIODS, history: bool = False,
                   forces: bool = True, step_scale: float = 1.0) -> list[LiftOffResult]:
    """Lift-offs of the pairs (radius_m[i], loads_kN[i]) (module docstring), integrated together
    with a fixed RK4 step; ``history``: keep every step (else only the first and the extremes),
    ``forces``: F_A (d'Alembert) at every step for its minimum; ``step_scale`` multiplies every
    member's step (< 1 for convergence studies)."""
    radii = np.atleast_1d(np.asarray(radii_m, float))
    loads = np.broadcast_to(np.atleast_1d(np.asarray(loads_kN, float)), radii.shape)
    eqs = [LiftOffEquations(model, float(model.geometry.theta_at_radius(r)), float(w), hoist)
           for r, w in zip(radii, loads)]
    B = _Batch(eqs)
    n = B.n
    lin = [e._linearised() for e in eqs]
    T1 = np.array([p[0] for p in lin])
    k_eff = np.array([1.0 / (1.0 / e.stiffness() + tip_compliance_m_N(model, e.theta)) for e in eqs])
    T_rope = 2 * np.pi * np.sqrt(B.m / k_eff)  # the load on the rope and the tip in series
    # each member its own step (and time): the rope period and the stability limit
    dt = step_scale * np.minimum(T_rope / steps_per_rope_period,
                                 STABLE_STEP / np.array([p[2] for p in lin]))
    t_lift_guess = B.W / (k_eff * B.v_h)
    t_stop = 4.0 * t_lift_guess + (periods + 1.0) * T1  # a bound: the load has lifted long before
    x = np.zeros((len(eqs), 2 * (n + 1)))
    x[:, :n] = np.array([e.eta0 for e in eqs]).reshape(len(eqs), n)
    lift = np.full(len(eqs), np.nan)
    slack_t = np.full(len(eqs), np.nan)
    end = t_stop.copy()
    peak = _Extreme(len(eqs))
    minFA = _Extreme(len(eqs), -1.0)
    landed = [[] for _ in eqs]
    rows = [[] for _ in eqs]
    all_idx = np.arange(len(eqs))
    jack = _JackAtRest(model, [e.theta for e in eqs]) if forces else None
    t = np.zeros(len(eqs))
    xd, T_prev = B.deriv(t, x, all_idx)
    _record(model, rows, history, all_idx, np.zeros(len(eqs)), x, xd, T_prev, B.ground, jack,
            minFA, peak, [e.theta for e in eqs])
    while True:
        act = all_idx[t < end - 1e-12]
        if not len(act):
            break
        ta = t[act]
        h = np.minimum(dt[act], end[act] - ta)
        xo, To = x[act], T_prev[act]
        xn = B.step(ta, xo, h, act)
        _, Tn = B.deriv(ta + h, xn, act)
        # lift-off inside the step: split it where T reaches W (linear interpolation)
        g = B.ground[act]
        up = g & (Tn >= B.W[act])
        if up.any():
            j = act[up]
            s = np.clip((B.W[j] - To[up]) / np.maximum(Tn[up] - To[up], 1e-300), 0.0, 1.0)
            part = B.step(ta[up], xo[up], s * h[up], j)
            B.ground[j] = False
            xn[up] = B.step(ta[up] + s * h[up], part, (1 - s) * h[up], j)
            lift[j] = np.where(np.isnan(lift[j]), ta[up] + s * h[up], lift[j])  # the first lift-off
            end[j] = ta[up] + s * h[up] + periods * T1[j]  # ... the run ends after the last one
        # landing inside the step: split where z returns to 0; the ground holds the load
        down = ~g & (xn[:, n] < 0.0)
        if down.any():
            j = act[down]
            z0, z1 = xo[down, n], xn[down, n]
            s = np.clip(z0 / np.maximum(z0 - z1, 1e-300), 0.0, 1.0)
            part = B.step(ta[down], xo[down], s * h[down], j)
            part[:, n] = 0.0
            part[:, 2 * n + 1] = 0.0
            B.ground[j] = True
            for jj, tt in zip(j, ta[down] + s * h[down]):
                landed[jj].append(float(tt))
            xn[down] = B.step(ta[down] + s * h[down], part, (1 - s) * h[down], j)
        x[act] = xn
        t[act] = ta + h
        xd, Tn = B.deriv(t[act], xn, act)
        T_prev[act] = Tn
        sl = act[~B.ground[act] & (Tn <= 0.0) & np.isnan(slack_t[act])]
        slack_t[sl] = t[sl]
        _record(model, rows, history, act, t[act], xn, xd, Tn, B.ground[act], jack, minFA, peak,
                [eqs[i].theta for i in act])
    out = []
    for i, e in enumerate(eqs):
        r = rows[i]
        tt = np.array([q[0] for q in r])
        X = np.array([q[1] for q in r])
        Tr = np.array([q[2] for q in r])
        og = np.array([q[3] for q in r], bool)
        warn = [f"the load touches the ground again at t = {tl:.3f} s" for tl in landed[i]]
        if not math.isnan(slack_t[i]):
            warn.append(f"the rope goes slack (the load is thrown up) at t = {slack_t[i]:.3f} s")
        if math.isnan(lift[i]):
            warn.append("the load did not leave the ground in the simulated time")
        FA = FA_dal = np.full(len(tt), np.nan)
        if history and forces:
            e.on_ground = True
            FA, FA_dal = lift_off_jack_reactions(model, e, tt, X, og, Tr)
        dh = (np.array([e.tip_height(xi[:n]) - e.h0 for xi in X]) if n else np.zeros(len(tt)))
        out.append(LiftOffResult(
            radius_m=float(radii[i]), theta_rad=e.theta, load_kN=float(loads[i]), hoist=hoist,
            t=tt, rope_force_N=Tr, load_height_m=X[:, n], on_ground=og, eta=X[:, :n],
            tip_height_change_m=dh, F_A_N=FA, F_A_dalembert_N=FA_dal, hanging_length_m=e.ell0,
            rope_stiffness_N_m=e.stiffness(), lift_time_s=float(lift[i]),
            peak_rope_force_N=float(peak.value[i]),
            min_F_A_N=float(minFA.value[i]) if forces else math.nan,
            lowest_period_s=float(T1[i]), n_rhs=B.n_eval, warnings=warn))
    return out


class _Extreme:
    """The running maximum of a sampled signal per member, each local maximum refined by the
    parabola through it and its two neighbours (error O(dt³) instead of O(dt²))."""

    def __init__(self, n_members: int, sign: float = 1.0):
        self.sign = sign
        self.best = np.full(n_members, -np.inf)
        self.t = np.full((n_members, 2), np.nan)  # the two previous samples
        self.y = np.full((n_members, 2), np.nan)

    def add(self, idx, t, y):
        y = self.sign * np.asarray(y, float)
        t = np.broadcast_to(np.asarray(t, float), y.shape)
        np.maximum.at(self.best, idx, y)
        t0, t1 = self.t[idx, 0], self.t[idx, 1]
        y0, y1 = self.y[idx, 0], self.y[idx, 1]
        peak = (y1 >= y0) & (y1 >= y) & np.isfinite(y0)
        if peak.any():
            a, b, c = t0[peak] - t1[peak], t[peak] - t1[peak], None
            da, db = y0[peak] - y1[peak], y[peak] - y1[peak]
            den = a * b * (a - b)
            with np.errstate(divide="ignore", invalid="ignore"):
                A = (da * b - db * a) / den  # y = y1 + B s + A s², s = t − t1
                B_ = (db * a * a - da * b * b) / den
                s_v = -B_ / (2 * A)
                ok = (A < 0) & (s_v >= a) & (s_v <= b)
                vert = np.where(ok, y1[peak] - B_ * B_ / (4 * A), y1[peak])
            np.maximum.at(self.best, idx[peak], vert)
            del c
        self.t[idx, 0], self.t[idx, 1] = t1, t
        self.y[idx, 0], self.y[idx, 1] = y1, y

    @property
    def value(self):
        return self.sign * self.best


class _JackAtRest:
    """F_A by d'Alembert about the tipping edge, per member, fast: the bracket, piston, tube and
    oil are at rest (their moment is computed once per member); the boom's cloud with its modal
    motion and the rope's pull on the tip change (the same terms as :func:`_rest_bodies`)."""

    def __init__(self, model: CraneModel, theta):
        self.model = model
        th = np.asarray(theta, float)
        zero = np.zeros(len(th))
        B = np.asarray(model.geometry.jack_front)
        g = model.gravity_term
        lk = model.geometry.linkage_rates(th, zero, zero)
        self.H_rigid = (bracket_points(model, rot(th), zero, zero).inertia_weight_moment(B, g)
                        + cylinder_points(model, lk).inertia_weight_moment(B, g))

    def __call__(self, idx, theta, x, xd, T):
        model = self.model
        n = model.boom.n_modes
        th = np.asarray(theta, float)
        zero = np.zeros(len(th))
        eta, etad, etadd = x[:, :n], x[:, n + 1:2 * n + 1], xd[:, n + 1:2 * n + 1]
        upper, cyl, rope, _, _ = _rest_bodies(model, th, eta, etad, etadd, T, bodies=False)
        B = np.asarray(model.geometry.jack_front)
        H = (self.H_rigid[idx] + rope.inertia_weight_moment(B, model.gravity_term)
             + boom_points(model, rot(th), th, zero, zero, eta, etad, etadd)
             .inertia_weight_moment(B, model.gravity_term))
        return (model.chassis_moment_Nm - H) / model.geometry.arm_jacks_m


def _record(model, rows, history, idx, t, x, xd, T, ground, forces, minFA, peak, theta):
    """Keep the step (every step with ``history``, else the first only) and update the extremes
    of the rope force and of F_A (d'Alembert, :class:`_JackAtRest`; :class:`_Extreme`)."""
    peak.add(idx, t, T)
    if forces is not None and forces is not False:
        minFA.add(idx, t, forces(idx, theta, x, xd, T))
    tt = np.broadcast_to(np.asarray(t, float), (len(idx),))
    for k, i in enumerate(idx):
        if history or not rows[i]:
            rows[i].append((float(tt[k]), x[k].copy(), float(T[k]), bool(ground[k])))


def simulate_lift_off(model: CraneModel, radius_m: float, load_kN: float, hoist: Hoist,
                      **kw) -> LiftOffResult:
    """One lift-off with its full history (:func:`lift_off_batch` of one pair)."""
    return lift_off_batch(model, [radius_m], [load_kN], hoist, history=True, **kw)[0]


def tip_compliance_m_N(model: CraneModel, theta: float) -> float:
    """Static compliance of the boom tip along gravity, c = Ŷ¹ᵀ Φ_C K_t⁻¹ Φ_Cᵀ Ŷ¹ (m/N), of the
    reduced boom (second order: K_t with the geometric stiffness of its own weight); 0 rigid."""
    b = model.boom
    if not b.n_modes:
        return 0.0
    thw = theta - model.load_case.tilt_rad
    c = b.phi_tip.T @ np.array([math.sin(thw), math.cos(thw)])
    K = b.stiffness_modal
    if b.second_order:
        K = K - model.gravity * math.sin(thw) * b.fs_weight
    return float(c @ np.linalg.solve(K, c))


def _rest_bodies(model: CraneModel, th, eta, etad, etadd, tension, bodies=True):
    """The crane's mass points at rest at θ with the boom's modal motion, and the rope's pull T
    along gravity on the tip as a massless point (per row): (upper, cylinder, rope, linkage, tip)."""
    nt = len(th)
    zero = np.zeros(nt)
    R = rot(th)
    geo = model.geometry
    b = model.boom
    n = b.n_modes
    tip1 = np.tile(np.array([geo.tip_station, 0.0]), (nt, 1))
    if n:
        tip1 = tip1 + eta @ b.phi_tip.T
        if b.second_order:
            tip1[:, 0] -= 0.5 * np.einsum("ti,ij,tj->t", eta, b.fs_tip, eta)
    tip = np.asarray(geo.A0) + np.einsum("tij,tj->ti", R, tip1)
    a = model.load_case.tilt_rad
    F_rope = np.asarray(tension, float)[:, None] * np.array([math.sin(a), -math.cos(a)])
    z1 = np.zeros((nt, 1))
    rope = MassPoints(tip[:, None], np.zeros((nt, 1, 2)), np.zeros((nt, 1, 2)), z1, z1, z1, z1,
                      f_ext=F_rope[:, None])  # a massless point carrying the rope's pull
    if not bodies:
        return None, None, rope, None, tip
    lk = geo.linkage_rates(th, zero, zero)
    upper = _stack(boom_points(model, R, th, zero, zero, eta, etad, etadd),
                   bracket_points(model, R, zero, zero))
    cyl = cylinder_points(model, lk)
    return upper, cyl, rope, lk, tip


def lift_off_jack_reactions(model: CraneModel, eq: LiftOffEquations, t, X, on_ground, tension):
    """F_A at the steps (eq. 21 through the joint forces, and d'Alembert about the tipping edge):
    the crane at rest at θ with the boom's modal motion, the rope force T along gravity on the
    tip (the only load on the crane: the ground carries the rest of the load's weight)."""
    n = eq.n
    nt = len(t)
    th = np.full(nt, eq.theta)
    etadd = np.empty((nt, n))
    for k in range(nt):
        eq.on_ground = bool(on_ground[k])
        etadd[k] = eq.rhs(t[k], X[k])[n + 1:2 * n + 1]
    upper, cyl, rope, lk, tip = _rest_bodies(model, th, X[:, :n], X[:, n + 1:2 * n + 1],
                                             etadd, tension)
    jf = joint_forces(model, upper, cyl, rope, lk, th, tip)
    return jack_rear_eq21(model, jf["F_A0"], jf["F_B0"]), jack_rear_dalembert(model, upper, cyl, rope)
