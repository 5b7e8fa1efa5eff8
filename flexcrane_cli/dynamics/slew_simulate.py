"""``simulate_slew()``: one slew of the crane with the hook load swinging in 3-D, and the
stabilising moment about every footprint edge over time (docs/slewing_motion.md §4, §5).

The equations are those of :mod:`.slew_motion` (turning frame, rope direction e as a unit
vector). They are integrated by scipy's ``solve_ivp`` segment by segment between the profile's
breakpoints: DOP853 for the rigid boom (the pendulum alone: not stiff), Radau for the flexible
one (the axial and foot-span modes are stiff); several hook loads are integrated together
(independent blocks).

Edge moments (eq. 21 generalised to 3-D, d'Alembert): every moving mass i contributes its
weight and inertia force F_i = −m_i (a_i + g Ẑ) at r_i, every rod the couple −dH_i/dt of its
turning (H = J ψ̇ (Ẑ − a a_z) about its centre, a its axis), the carrier its weight at its
centre. With the resultant F and its moment M about the slew axis at ground height S_g (both
in the fixed frame), the moment about the edge e (point P_e, outward normal n_e) that holds
the crane down is

    margin_e = M · (n_e × Ẑ) + n_e · (S − P_e) F_z − W_carrier n_e · (c_carrier − P_e)

— at rest and ψ = 0 about the front edge this is A·F_A of eq. (21). The crane tips about e
when margin_e ≤ 0.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry.footprint import EDGE_NAMES, support_edges
from .simulate import SimulationError, validity_warnings
from .slew_motion import (CONSTRAINT_RATE_PER_PENDULUM_RATE, Z_HAT, SlewCrane, SlewSettings, j3,
                          j3sq, slew_profile)

KN = 1000.0
J3 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # Ẑ × ·
J3SQ = J3 @ J3
#: Output grid: at most this step relative to a ramp and to the shortest period resolved (the
#: pendulum and the lowest boom mode); tipping is searched on the output steps.
STEPS_PER_RAMP = 20
STEPS_PER_PERIOD = 20
MAX_OUTPUT_STEPS = 200_000


class SlewError(SimulationError):
    """A numerical failure of a slew simulation, with what was simulated and where."""


def output_times_s(crane: SlewCrane, settings: SlewSettings) -> np.ndarray:
    """0 .. slew time + dwell, at the finest of solver.output_step_s, a ramp / STEPS_PER_RAMP
    and the pendulum's or the lowest boom mode's period / STEPS_PER_PERIOD."""
    end = settings.slew_time_s + settings.dwell_s
    periods = [2 * math.pi * math.sqrt(crane.rope_length_m / crane.gravity)]
    if crane.n_in:
        periods.append(1.0 / float(np.min(crane.model.boom.modes.frequency_Hz)))
    if crane.n_lat:
        periods.append(1.0 / float(np.min(crane.lateral.frequency_Hz)))
    dt = min(settings.output_step_s, settings.ramp_s / STEPS_PER_RAMP,
             min(periods) / STEPS_PER_PERIOD)
    n = int(math.ceil(end / dt - 1e-9)) + 1
    if n > MAX_OUTPUT_STEPS:
        raise SlewError(f"{settings.label()}: {n} output steps of {dt:.3g} s; at most "
                        f"{MAX_OUTPUT_STEPS}: use a shorter slew or dwell, or a longer "
                        f"solver.output_step_s")
    return np.linspace(0.0, end, n)


@dataclass
class SlewEquations:
    """First-order form of the slewing equations for a batch of hook-load masses: per load the
    state [q (n_b), e (3), q̇, ė], flattened over the batch."""

    crane: SlewCrane
    settings: SlewSettings
    load_mass: np.ndarray
    n_eval: int = 0

    def __post_init__(self):
        cr = self.crane
        self.load_mass = np.atleast_1d(np.asarray(self.load_mass, float))
        self.profile = slew_profile(self.settings)
        self.nb = cr.n_b
        self.k = 2 * (self.nb + 3)
        self.K = cr.stiffness(self.load_mass)  # (B, n_b, n_b)
        self.M_inv = np.linalg.inv(cr.M) if self.nb else np.zeros((0, 0))
        rate = math.sqrt(cr.gravity / cr.rope_length_m) * CONSTRAINT_RATE_PER_PENDULUM_RATE
        self.alpha = rate
        # constant operators of the fast right-hand side (one ψ̇, ψ̈ for the whole batch)
        self._J3T = J3.T.copy()
        self._J3sqT = J3SQ.T.copy()
        gs = cr.gravity * math.sin(cr.theta_rad)
        self._K0 = cr.K - gs * cr.KG_weight
        self._gs_mL = gs * self.load_mass[:, None]
        self._has_kg = bool(np.any(cr.KG_tip))
        self._NCt = cr.tip_N.T.copy()
        self._gZ = cr.gravity * Z_HAT
        self._gp = cr.gravity * cr.p
        from .slew_compiled import slew_rhs

        pr = self.profile
        kind = {"cycloidal": 0.0, "trapezoidal": 1.0}[pr.profile]
        c = np.ascontiguousarray
        self._compiled = slew_rhs
        self._compiled_args = (
            np.array([kind, pr.s_start, pr.v0, pr.t1, pr.t2, pr.motion_time_s]), self.nb,
            c(cr.tip_r0, float), c(cr.tip_N, float), c(cr.G, float), c(cr.Q, float), c(cr.h, float),
            c(cr.c, float), c(self._gp, float), c(self._K0, float), c(cr.KG_tip, float),
            c(self._gs_mL[:, 0], float), c(cr.D, float), c(self.M_inv, float),
            c(self.load_mass, float), float(cr.rope_length_m), float(cr.gravity), float(self.alpha),
            float(self.settings.swing_damping_per_s))

    def initial_state(self) -> np.ndarray:
        """At rest in static equilibrium (boom sagged, rope vertical), (B, k)."""
        B = len(self.load_mass)
        x = np.zeros((B, self.k))
        x[:, :self.nb] = self.crane.static_state(self.load_mass)
        x[:, self.nb:self.nb + 3] = -Z_HAT
        return x

    def accelerations(self, psid, psidd, q, e, qd, ed, mL, K):
        """q̈, ë and the tension per unit load mass T/m_L (m/s²) for arrays with a leading axis
        (the loads of the batch, or the time steps of one load): ``psid``, ``psidd``, ``mL``
        of that length, ``K`` the stiffness (n_b, n_b) or one per row."""
        cr = self.crane
        g, ell = cr.gravity, cr.rope_length_m
        psid = np.asarray(psid, float)[:, None]
        psidd = np.asarray(psidd, float)[:, None]
        mL = np.asarray(mL, float)
        rC = cr.tip_r0 + q @ cr.tip_N.T
        vC_rel = qd @ cr.tip_N.T
        rL = rC + ell * e
        # load: N_C q̈ + ℓ ë + (T/m) e = fL, everything else of a_L, gravity and damping in fL
        fL = -(2 * psid * j3(vC_rel) + psidd * j3(rL) + psid**2 * j3sq(rL)
               + 2 * ell * psid * j3(ed) + g * Z_HAT + self.settings.swing_damping_per_s * ell * ed)
        ee = (e * e).sum(-1)
        fc = -(ed * ed).sum(-1) - 2 * self.alpha * (e * ed).sum(-1) - self.alpha**2 * 0.5 * (ee - 1)
        if self.nb:
            Kq = q @ K.T if K.ndim == 2 else np.einsum("lij,lj->li", K, q)
            fb = -(2 * psid * (qd @ cr.G.T) + psidd * (q @ cr.G.T + cr.h)
                   + psid**2 * (q @ cr.Q.T + cr.c) + g * cr.p + Kq + qd @ cr.D.T)
            w = e @ cr.tip_N  # N_Cᵀ e
            # (M + s w wᵀ) q̈ = fb + s w (eᵀ fL − ℓ fc), s = m_L/|e|² (T eliminated): Sherman–Morrison
            sm = (mL / ee)[:, None]
            rhs = fb + sm * ((e * fL).sum(-1) - ell * fc)[:, None] * w
            Mi_r, Mi_w = rhs @ self.M_inv.T, w @ self.M_inv.T
            qdd = Mi_r - Mi_w * (sm * (w * Mi_r).sum(-1, keepdims=True)
                                 / (1.0 + sm * (w * Mi_w).sum(-1, keepdims=True)))
            aC = qdd @ cr.tip_N.T
        else:
            qdd = np.zeros_like(q)
            aC = np.zeros_like(e)
        T_m = ((e * (fL - aC)).sum(-1) - ell * fc) / ee
        edd = (fL - aC - T_m[:, None] * e) / ell
        return qdd, edd, T_m

    def rhs(self, t, x):
        """ẋ of the batch, compiled (:mod:`.slew_compiled`; the same as :meth:`rhs_numpy`)."""
        self.n_eval += 1
        return self._compiled(t, x, *self._compiled_args)

    def rhs_numpy(self, t, x):
        """ẋ of the batch: :meth:`accelerations` written for one ψ̇, ψ̈ with constant matrices."""
        self.n_eval += 1
        cr = self.crane
        B, nb, ell = len(self.load_mass), self.nb, cr.rope_length_m
        X = x.reshape(B, self.k)
        q, e = X[:, :nb], X[:, nb:nb + 3]
        qd, ed = X[:, nb + 3:2 * nb + 3], X[:, 2 * nb + 3:]
        _, psid, psidd = self.profile.at(t)
        At = psidd * self._J3T + (psid * psid) * self._J3sqT
        rC = cr.tip_r0 + q @ self._NCt
        vrel = qd @ self._NCt + ell * ed
        fL = -((2.0 * psid) * (vrel @ self._J3T) + (rC + ell * e) @ At + self._gZ)
        if self.settings.swing_damping_per_s:
            fL -= (self.settings.swing_damping_per_s * ell) * ed
        ee = np.einsum("ij,ij->i", e, e)
        fc = (-np.einsum("ij,ij->i", ed, ed) - (2 * self.alpha) * np.einsum("ij,ij->i", e, ed)
              - (0.5 * self.alpha**2) * (ee - 1.0))
        if nb:
            fb = -(q @ (self._K0 + psidd * cr.G + (psid * psid) * cr.Q).T
                   + qd @ ((2.0 * psid) * cr.G + cr.D).T + (psidd * cr.h + (psid * psid) * cr.c + self._gp))
            if self._has_kg:
                fb += self._gs_mL * (q @ cr.KG_tip.T)
            w = e @ cr.tip_N
            sm = (self.load_mass / ee)[:, None]
            rhs = fb + (sm * (np.einsum("ij,ij->i", e, fL) - ell * fc)[:, None]) * w
            Mi_r, Mi_w = rhs @ self.M_inv.T, w @ self.M_inv.T
            qdd = Mi_r - Mi_w * (sm * np.einsum("ij,ij->i", w, Mi_r)[:, None]
                                 / (1.0 + sm * np.einsum("ij,ij->i", w, Mi_w)[:, None]))
            fL = fL - qdd @ self._NCt
        else:
            qdd = qd
        T_m = (np.einsum("ij,ij->i", e, fL) - ell * fc) / ee
        edd = (fL - T_m[:, None] * e) * (1.0 / ell)
        return np.concatenate([qd, ed, qdd, edd], axis=1).ravel()

    def jac_sparsity(self):
        from scipy.sparse import block_diag

        return block_diag([np.ones((self.k, self.k))] * len(self.load_mass), format="csc")


def _integrate(eqs: SlewEquations, t_out: np.ndarray) -> np.ndarray:
    from scipy.integrate import solve_ivp

    st = eqs.settings
    prof = eqs.profile
    bps = sorted({0.0, prof.t1, prof.t2, prof.motion_time_s, float(t_out[-1])})
    x = eqs.initial_state().ravel()
    xs = np.empty((len(t_out), len(x)))
    xs[0] = x
    stiff = eqs.nb > 0
    opts = dict(method="Radau" if stiff else "DOP853", rtol=st.rtol, atol=st.atol)
    if stiff and len(eqs.load_mass) > 1:
        opts["jac_sparsity"] = eqs.jac_sparsity()
    for a, b in zip(bps[:-1], bps[1:]):
        if b <= a:
            continue
        sel = (t_out > a) & (t_out <= b)
        t_seg = np.union1d(t_out[sel], [b])
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            sol = solve_ivp(eqs.rhs, (a, b), x, t_eval=t_seg, **opts)
        if sol.status != 0 or not np.all(np.isfinite(sol.y)):
            t_fail = sol.t[-1] if len(sol.t) else a
            raise SlewError(f"slew integration failed ({st.label()}) at t = {t_fail:.3f} s: "
                            f"{sol.message}; try a smaller solver.rtol or a longer slew time")
        keep = np.isin(t_seg, t_out[sel])
        xs[sel] = sol.y.T[keep]
        x = sol.y[:, -1]
    return xs


@dataclass
class SlewResult:
    """Time history of one slew (one hook load). Vectors are in the turning frame (u radial
    outwards, v tangential in the direction of increasing ψ, Ẑ up) unless named ``_fixed``."""

    settings: SlewSettings
    crane: SlewCrane
    t: np.ndarray
    psi: np.ndarray
    psi_dot: np.ndarray
    psi_ddot: np.ndarray
    q: np.ndarray  # (nt, n_b): η then ζ
    rope_dir: np.ndarray  # (nt, 3) e
    rope_dir_dot: np.ndarray  # (nt, 3) ė (turning-frame derivative)
    tension_N: np.ndarray
    tip_r: np.ndarray  # (nt, 3) turning frame, origin on the slew axis
    load_r: np.ndarray
    load_v: np.ndarray  # inertial velocity, turning-frame components
    load_a: np.ndarray  # inertial acceleration, turning-frame components
    force_fixed_N: np.ndarray  # (nt, 3) resultant of weights + inertia forces (fixed frame)
    moment_fixed_Nm: np.ndarray  # (nt, 3) its moment about the slew axis at ground height
    margins_Nm: np.ndarray  # (nt, 4) front, left, rear, right
    edge_lever_m: np.ndarray  # (4,)
    n_rhs: int = 0
    warnings: list = field(default_factory=list)
    flags: dict = field(default_factory=dict)
    q_dot: np.ndarray | None = None  # (nt, n_b) modal rates
    q_ddot: np.ndarray | None = None  # (nt, n_b) modal accelerations

    @property
    def load_mass_kg(self) -> float:
        return self.settings.load_kN * KN / self.crane.gravity

    def swing_angles_rad(self):
        """(radial, tangential, total): the rope's angle from the vertical projected on the
        vertical planes through u and v (positive outwards / ahead in +ψ) and its full angle."""
        e = self.rope_dir
        return (np.arctan2(e[:, 0], -e[:, 2]), np.arctan2(e[:, 1], -e[:, 2]),
                np.arccos(np.clip(-e[:, 2] / np.linalg.norm(e, axis=1), -1, 1)))

    def fixed(self, vec, offset: bool = False):
        """Turning-frame vectors in the fixed frame (``offset``: positions, + the slew axis)."""
        c, s = np.cos(self.psi), np.sin(self.psi)
        out = np.stack([c * vec[:, 0] - s * vec[:, 1], s * vec[:, 0] + c * vec[:, 1], vec[:, 2]], -1)
        if offset:
            out[:, :2] += self.crane.footprint.slew_axis_xy_m
        return out

    def to_dataframe(self):
        """The table of the slew's ``history.csv`` (docs/slewing_motion.md §6)."""
        import pandas as pd

        rad, tan, tot = self.swing_angles_rad()
        cr = self.crane
        ell = cr.rope_length_m
        lf, vf = self.fixed(self.load_r, offset=True), self.fixed(self.load_v)
        cols = {"t_s": self.t, "psi_deg": np.degrees(self.psi),
                "psi_rate_deg_s": np.degrees(self.psi_dot),
                "psi_acc_deg_s2": np.degrees(self.psi_ddot),
                "radius_m": np.full(len(self.t), cr.radius_m),
                "theta_deg": np.full(len(self.t), math.degrees(cr.theta_rad)),
                "swing_radial_deg": np.degrees(rad), "swing_tangential_deg": np.degrees(tan),
                "swing_deg": np.degrees(tot),
                "swing_radial_m": ell * self.rope_dir[:, 0],
                "swing_tangential_m": ell * self.rope_dir[:, 1],
                "load_x_m": lf[:, 0], "load_y_m": lf[:, 1], "load_z_m": lf[:, 2],
                "load_vx_m_s": vf[:, 0], "load_vy_m_s": vf[:, 1], "load_vz_m_s": vf[:, 2],
                "rope_tension_N": self.tension_N,
                "tip_radial_deflection_m": self.tip_r[:, 0] - cr.tip_r0[0],
                "tip_lateral_deflection_m": self.tip_r[:, 1] - cr.tip_r0[1],
                "tip_vertical_deflection_m": self.tip_r[:, 2] - cr.tip_r0[2]}
        for k, name in enumerate(EDGE_NAMES):
            cols[f"margin_{name}_Nm"] = self.margins_Nm[:, k]
        for k, name in enumerate(EDGE_NAMES):
            cols[f"reaction_{name}_N"] = self.margins_Nm[:, k] / self.edge_lever_m[k]
        for k in range(cr.n_in):
            cols[f"eta{k + 1}"] = self.q[:, k]
        for k in range(cr.n_lat):
            cols[f"zeta{k + 1}"] = self.q[:, cr.n_in + k]
        for name, flag in self.flags.items():
            cols[f"flag_{name}"] = flag
        return pd.DataFrame(cols)


def simulate_slew_batch(crane: SlewCrane, settings: SlewSettings, loads_kN,
                        margins_only: bool = False):
    """The same slew for several hook loads, integrated together; one :class:`SlewResult` per
    load, or with ``margins_only`` just (t, margins (n_loads, nt, 4))."""
    from dataclasses import replace

    loads = [float(w) for w in loads_kN]
    for w in loads:
        if not (w > 0 and math.isfinite(w)):
            raise SlewError(f"hook load must be a positive number of kN, got {w}")
    m = np.array(loads) * KN / crane.gravity
    t = output_times_s(crane, settings)
    eqs = SlewEquations(crane, settings, m)
    xs = _integrate(eqs, t).reshape(len(t), len(m), eqs.k)
    out = [postprocess(crane, replace(settings, load_kN=w), eqs, t, xs[:, j], j)
           for j, w in enumerate(loads)]
    for r in out:
        r.n_rhs = eqs.n_eval
    if margins_only:
        return t, np.array([r.margins_Nm for r in out])
    return out


def simulate_slew(crane: SlewCrane, settings: SlewSettings) -> SlewResult:
    """One slew (docs/slewing_motion.md)."""
    return simulate_slew_batch(crane, settings, [settings.load_kN])[0]


def postprocess(crane: SlewCrane, settings: SlewSettings, eqs: SlewEquations, t, xs, j: int) -> SlewResult:
    """Accelerations, tension, load motion and the edge moments at the steps t for load j."""
    nb = crane.n_b
    q, e = xs[:, :nb], xs[:, nb:nb + 3]
    qd, ed = xs[:, nb + 3:2 * nb + 3], xs[:, 2 * nb + 3:]
    psi, psid, psidd = eqs.profile(t)
    m_L = float(eqs.load_mass[j])
    qdd, edd, T_m = eqs.accelerations(psid, psidd, q, e, qd, ed, np.full(len(t), m_L), eqs.K[j])
    g, ell = crane.gravity, crane.rope_length_m
    w, wd = psid[:, None], psidd[:, None]
    rC = crane.tip_r0 + q @ crane.tip_N.T
    vC_rel, aC_rel = qd @ crane.tip_N.T, qdd @ crane.tip_N.T
    rL = rC + ell * e
    vL = vC_rel + w * j3(rC) + ell * (ed + w * j3(e))
    aC = aC_rel + 2 * w * j3(vC_rel) + wd * j3(rC) + w**2 * j3sq(rC)
    aL = aC + ell * (edd + 2 * w * j3(ed) + wd * j3(e) + w**2 * j3sq(e))
    # every moving mass: boom cloud, rigid turning parts, load
    rg = crane.cloud_r0[None] + np.einsum("gak,tk->tga", crane.cloud_N, q)
    vg = np.einsum("gak,tk->tga", crane.cloud_N, qd)
    ag = (np.einsum("gak,tk->tga", crane.cloud_N, qdd) + 2 * w[..., None] * j3(vg)
          + wd[..., None] * j3(rg) + (w**2)[..., None] * j3sq(rg))
    rp = crane.rigid
    ar = wd[..., None] * j3(rp.r_m)[None] + (w**2)[..., None] * j3sq(rp.r_m)[None]
    Sg = np.array([0.0, 0.0, crane.ground_z_m])
    F = (-(crane.cloud_m[None, :, None] * (ag + g * Z_HAT)).sum(1)
         - (rp.m_kg[None, :, None] * (ar + g * Z_HAT)).sum(1) - m_L * (aL + g * Z_HAT))
    M = (np.cross(rg - Sg, -crane.cloud_m[None, :, None] * (ag + g * Z_HAT)).sum(1)
         + np.cross(rp.r_m[None] - Sg, -rp.m_kg[None, :, None] * (ar + g * Z_HAT)).sum(1)
         + np.cross(rL - Sg, -m_L * (aL + g * Z_HAT)))
    # the rods' turning: dH/dt = J ψ̈ (Ẑ − a a_z) − J ψ̇² a_z (Ẑ × a), turning-frame components
    ax = rp.axis
    dH = (rp.J_kg_m2[:, None] * (Z_HAT - ax * ax[:, 2:3]))[None] * wd[..., None] \
        - (rp.J_kg_m2[:, None] * ax[:, 2:3] * j3(ax))[None] * (w**2)[..., None]
    M = M - dH.sum(1)
    res = SlewResult(settings, crane, t, psi, psid, psidd, q, e, ed, m_L * T_m, rC, rL, vL, aL,
                     F, M, np.zeros((len(t), 4)), np.zeros(4))
    Ff, Mf = res.fixed(F), res.fixed(M)
    res.margins_Nm, res.edge_lever_m = edge_margins(crane.footprint, Ff, Mf)
    res.q_dot, res.q_ddot = qd, qdd
    res.flags = dict(slack_rope=res.tension_N <= 0.0,
                     large_swing=np.degrees(res.swing_angles_rad()[2]) > settings.max_swing_deg,
                     large_deflection=np.linalg.norm(rC - crane.tip_r0, axis=1)
                     > settings.max_tip_deflection_fraction * crane.model.geometry.tip_station)
    res.warnings += validity_warnings(res.flags, settings, t, psi, "psi")
    return res


def edge_margins(footprint, F_fixed, M_fixed):
    """margin_e (nt, 4) of the module docstring from the resultant F and its moment M about the
    slew axis at ground height (fixed frame, (nt, 3)); and the edges' levers a_e (the largest
    distance of a jack from the edge: margin / a_e is the equivalent reaction)."""
    edges = support_edges(footprint.jacks_xy_m)
    n = edges.normal  # (4, 2)
    axis = np.stack([n[:, 1], -n[:, 0]], -1)  # n × Ẑ (horizontal)
    to_S = ((footprint.slew_axis_xy_m - edges.point_m) * n).sum(-1)
    to_car = ((footprint.carrier_cg_xy_m - edges.point_m) * n).sum(-1)
    margin = (M_fixed[:, None, :2] * axis[None]).sum(-1) + to_S[None] * F_fixed[:, 2:3] \
        - footprint.carrier_weight_N * to_car[None]
    return margin, edges.lever_m
