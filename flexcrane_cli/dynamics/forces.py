"""Constraint forces, jack reaction and energy from a solved motion (docs/model.md §5, §6).

Given θ(t) and the solved η, φ with their rates and accelerations, every material point's
acceleration is known. The multipliers of the joints follow from Newton–Euler balances:

* cylinder assembly (bodies 3, 4 and the oil; internal piston force and sliding contact
  cancel), moments about B0:  (D − B0) × F_D = H_cyl(B0);
* boom + bracket (bodies 1, 2; internal sliding joint and elastic forces cancel), moments
  about A0:  (D − A0) × (−F_D) + (C − A0) × F_rope = H_up(A0);

with H_X(O) = Σ (r − O) × m (a + g ŷ) + Σ J α the inertia-plus-weight moment (on a tilted
stand a + γ, γ = (−g sin α, g cos α); external forces, the wind, are subtracted:
docs/load_cases.md). That fixes the
force F_D of body 2 on body 3 at D. Then the piston force (multiplier of eq. 19, pushing the
piston out) from body 3 along the axis, and the forces exerted on the chassis at A0 and B0.
The hydraulic force acts between piston and cylinder, so its reaction reaches the chassis
through B0. F_A follows from equation (21); :func:`jack_rear_dalembert` computes it a second
way, from the moment of all inertia and weight forces about the tipping edge.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.linkage import rot
from ..model.crane import CraneModel


def cross2(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _j(v):
    return np.stack([-v[..., 1], v[..., 0]], -1)


def _apply(R, v):
    """R v for stacks of rotation matrices and vectors (explicit: faster than einsum)."""
    return np.stack([R[..., 0, 0] * v[..., 0] + R[..., 0, 1] * v[..., 1],
                     R[..., 1, 0] * v[..., 0] + R[..., 1, 1] * v[..., 1]], -1)


def _gravity(g):
    """γ of a + γ: (0, g) for the scalar g of a level stand, else the given vector."""
    return np.array([0.0, g]) if np.ndim(g) == 0 else np.asarray(g, float)


@dataclass
class MassPoints:
    """Moving masses at one set of time steps: position, velocity, acceleration (n frame),
    mass; and rigid rotary inertias J with their angular velocity and acceleration; the
    external forces on the points besides gravity (``f_ext``, the wind; None: none)."""

    r: np.ndarray  # (nt, k, 2)
    v: np.ndarray
    a: np.ndarray
    m: np.ndarray  # (nt, k) or (k,)
    J: np.ndarray  # (nt, k)
    omega: np.ndarray
    alpha: np.ndarray
    f_ext: np.ndarray | None = None  # (nt, k, 2)

    def _force(self, g):
        f = self.m[..., None] * (self.a + _gravity(g))
        return f if self.f_ext is None else f - self.f_ext

    def inertia_weight_moment(self, origin, g):
        """H(O) = Σ (r − O) × (m (a + g ŷ) − F_ext) + Σ J α, per time step (``g``: the scalar
        g, or the vector γ of a tilted stand)."""
        f = self._force(g)
        return cross2(self.r - np.asarray(origin), f).sum(-1) + (self.J * self.alpha).sum(-1)

    def inertia_weight_force(self, g):
        return self._force(g).sum(-2)

    def kinetic_energy(self):
        return 0.5 * (self.m * (self.v**2).sum(-1)).sum(-1) + 0.5 * (self.J * self.omega**2).sum(-1)

    def potential_energy(self, g):
        if np.ndim(g) == 0:
            return g * (self.m * self.r[..., 1]).sum(-1)
        return (self.m * (self.r @ np.asarray(g, float))).sum(-1)  # −Σ m g⃗·r, g⃗ = −γ

    def external_power(self):
        """Σ F_ext · v: the power of the wind on the points."""
        return np.zeros(self.r.shape[0]) if self.f_ext is None else (self.f_ext * self.v).sum((-1, -2))


def _stack(*parts: MassPoints) -> MassPoints:
    """Concatenate mass-point sets along the point axis (all arrays already (nt, k, ...))."""
    fields = ("r", "v", "a", "m", "J", "omega", "alpha")
    f_ext = None
    if any(p.f_ext is not None for p in parts):
        f_ext = np.concatenate([p.f_ext if p.f_ext is not None else np.zeros_like(p.r)
                                for p in parts], axis=1)
    return MassPoints(*(np.concatenate([getattr(p, f) for p in parts], axis=1) for f in fields),
                      f_ext=f_ext)


def wind_force_points(model: CraneModel, theta, factor, n_points=None):
    """The boom's drag at its quadrature points, λ_g F_b X̂ (nt, n_g, 2) in the crane frame, at
    ``factor`` × the full pressure (docs/load_cases.md §1); None in still air."""
    lc = model.load_case
    if not lc.has_wind or lc.boom_drag_coefficient == 0:
        return None
    Fb = np.broadcast_to(lc.boom_wind_N(theta, factor), np.shape(theta))
    return (Fb[:, None, None] * lc.boom_width_area_m2[None, :, None]) * lc.wind_direction


def load_wind_force(model: CraneModel, load_mass, factor, nt):
    """The hook load's drag q c A X̂ (nt, 2) in the crane frame; None in still air."""
    lc = model.load_case
    if not lc.has_wind:
        return None
    F = np.broadcast_to(lc.load_wind_N(load_mass, factor), (nt,))
    return F[:, None] * lc.wind_direction


def boom_points(model: CraneModel, R, th, thd, thdd, eta, etad, etadd, wind=None) -> MassPoints:
    """Body 1: the boom's mass cloud, q_g = q0_g + Φ_g η in n¹ (second order: + e_x u_g with
    the foreshortening u_g = −½ ηᵀG_gη, docs/second_order.md); ``wind``: the drag at
    the points (:func:`wind_force_points`)."""
    b = model.boom
    nt = len(th)
    A0 = np.asarray(model.geometry.A0)
    q = np.stack([b.fe.cloud_s, np.zeros_like(b.fe.cloud_s)], -1) + np.einsum("gck,tk->tgc", b.phi_cloud, eta)
    qd = np.einsum("gck,tk->tgc", b.phi_cloud, etad)
    qdd = np.einsum("gck,tk->tgc", b.phi_cloud, etadd)
    if b.second_order:  # u = −½ηᵀGη, u̇ = −ηᵀGη̇, ü = −(ηᵀGη̈ + η̇ᵀGη̇), as (η⊗·) @ G_flat
        Gf = b.fs_cloud.reshape(len(b.fe.cloud_m), -1).T  # (n², n_g)
        nt_, n = eta.shape

        def quad(x, y):
            return (x[:, :, None] * y[:, None, :]).reshape(nt_, n * n) @ Gf

        q[..., 0] -= 0.5 * quad(eta, eta)
        qd[..., 0] -= quad(eta, etad)
        qdd[..., 0] -= quad(eta, etadd) + quad(etad, etad)
    w, wd = thd[:, None, None], thdd[:, None, None]
    v1 = w * _j(q) + qd
    a1 = qdd + 2 * w * _j(qd) + wd * _j(q) - w**2 * q
    ng = len(b.fe.cloud_m)
    z = np.zeros((nt, ng))
    return MassPoints(A0 + _apply(R[:, None], q), _apply(R[:, None], v1), _apply(R[:, None], a1),
                      np.tile(b.fe.cloud_m, (nt, 1)), z, z, z, wind)


def bracket_points(model: CraneModel, R, thd, thdd) -> MassPoints:
    """Body 2: rigid with n¹, centroid along A0→D."""
    nt = len(thd)
    A0 = np.asarray(model.geometry.A0)
    ang = model.bracket_angle_rad
    rb = np.broadcast_to(model.bracket.centroid_m * np.array([np.cos(ang), np.sin(ang)]), (nt, 2))
    return MassPoints((A0 + _apply(R, rb))[:, None], _apply(R, thd[:, None] * _j(rb))[:, None],
                      _apply(R, thdd[:, None] * _j(rb) - thd[:, None] ** 2 * rb)[:, None],
                      np.full((nt, 1), model.bracket.mass_kg),
                      np.full((nt, 1), model.bracket.inertia_kg_m2), thd[:, None], thdd[:, None])


def cylinder_points(model: CraneModel, lk, include_oil=True) -> MassPoints:
    """Bodies 3, 4 and the oil column on the cylinder line B0–D (the oil turns with the tube)."""
    geo = model.geometry
    B0 = np.asarray(geo.B0)
    s, sd, sdd = lk["s"], lk["s_dot"], lk["s_ddot"]
    bd, bdd, e, n = lk["beta_dot"], lk["beta_ddot"], lk["e"], lk["n"]
    nt = len(s)

    def on_axis(x, xd, xdd):
        r = B0 + x[:, None] * e
        v = xd[:, None] * e + (x * bd)[:, None] * n
        a = (xdd - x * bd**2)[:, None] * e + (x * bdd + 2 * xd * bd)[:, None] * n
        return r, v, a

    x3 = s - geo.piston_length + model.piston.centroid_m
    r3, v3, a3 = on_axis(x3, sd, sdd)
    r4, v4, a4 = on_axis(np.full(nt, model.cylinder.centroid_m), np.zeros(nt), np.zeros(nt))
    s_head = s - geo.piston_length
    m_oil = (model.oil_density * model.oil_area_m2 * s_head) if include_oil else np.zeros(nt)
    J_oil = m_oil * (3 * model.oil_radius_m**2 + s_head**2) / 12.0
    ro, vo, ao = on_axis(s_head / 2, np.zeros(nt), np.zeros(nt))
    return MassPoints(np.stack([r3, r4, ro], 1), np.stack([v3, v4, vo], 1), np.stack([a3, a4, ao], 1),
                      np.stack([np.full(nt, model.piston.mass_kg), np.full(nt, model.cylinder.mass_kg),
                                m_oil], 1),
                      np.stack([np.full(nt, model.piston.inertia_kg_m2),
                                np.full(nt, model.cylinder.inertia_kg_m2), J_oil], 1),
                      np.stack([bd] * 3, 1), np.stack([bdd] * 3, 1))


def load_points(load_r, load_v, load_a, load_mass, wind=None) -> MassPoints:
    nt = len(load_r)
    z = np.zeros((nt, 1))
    return MassPoints(load_r[:, None], load_v[:, None], load_a[:, None],
                      np.broadcast_to(np.asarray(load_mass, float), (nt,))[:, None].copy(), z, z, z,
                      None if wind is None else wind[:, None])


def moving_masses(model: CraneModel, th, thd, thdd, eta, etad, etadd, load_r, load_v, load_a,
                  load_mass, include_oil=True, wind_factor=None):
    """Mass points of every moving body at each time step: (upper, cylinder, load, linkage);
    ``wind_factor``: q(t)/q of the wind at the steps (None: still air)."""
    R = rot(th)
    lk = model.geometry.linkage_rates(th, thd, thdd)
    bw = lw = None
    if wind_factor is not None:
        bw = wind_force_points(model, th, wind_factor)
        lw = load_wind_force(model, load_mass, wind_factor, len(th))
    upper = _stack(boom_points(model, R, th, thd, thdd, eta, etad, etadd, bw),
                   bracket_points(model, R, thd, thdd))
    return (upper, cylinder_points(model, lk, include_oil),
            load_points(load_r, load_v, load_a, load_mass, lw), lk)


def joint_forces(model: CraneModel, upper: MassPoints, cyl: MassPoints, load: MassPoints, lk,
                 theta, tip_r):
    """Piston force, force F_D of body 2 on 3, rope force on the boom, and the forces that
    boom + bracket (at A0) and cylinder (at B0) exert on the chassis. All (nt, ...) arrays."""
    g = model.gravity_term
    geo = model.geometry
    A0, B0 = np.asarray(geo.A0), np.asarray(geo.B0)
    e, n, s = lk["e"], lk["n"], lk["s"]
    D = geo.eye_position(theta)
    F_rope = -load.inertia_weight_force(g)  # rope on the boom tip = −m_L (p̈ + g ŷ)
    f_n = cyl.inertia_weight_moment(B0, g) / s
    rDA = D - A0
    rhs = cross2(tip_r - A0, F_rope) - upper.inertia_weight_moment(A0, g)
    f_e = (rhs - f_n * cross2(rDA, n)) / cross2(rDA, e)
    F_D = f_e[:, None] * e + f_n[:, None] * n
    m3 = cyl.m[:, 0]
    piston_force = m3 * ((cyl.a[:, 0] + _gravity(g)) * e).sum(-1) - (F_D * e).sum(-1)
    F_B0 = F_D - cyl.inertia_weight_force(g)
    F_A0 = -upper.inertia_weight_force(g) - F_D + F_rope
    return dict(piston_force=piston_force, F_D=F_D, F_rope=F_rope, F_A0=F_A0, F_B0=F_B0)


def jack_rear_eq21(model: CraneModel, F_A0, F_B0):
    """F_A = (1/A)(−F_A01 A1 − F_A02 A2 − F_B01 B1 − F_B02 B2 + F_C C), equation (21)."""
    g = model.geometry
    return (-F_A0[..., 0] * g.arm_A1_m - F_A0[..., 1] * g.arm_A2_m - F_B0[..., 0] * g.arm_B1_m
            - F_B0[..., 1] * g.arm_B2_m + model.chassis_moment_Nm) / g.arm_jacks_m


def jack_front_eq21_mirror(model: CraneModel, F_A0, F_B0):
    """F_B, the front-jack reaction: equation (21) mirrored about the rear jack A (the chassis'
    moment balance about A), A·F_B = F_C (x_CG − x_A) − (x_A0 − x_A) F_A0y + (y_A0 − y_A) F_A0x
    − (x_B0 − x_A) F_B0y + (y_B0 − y_A) F_B0x. The crane tips backwards when F_B ≤ 0."""
    g = model.geometry
    xA, yA = g.jack_rear
    return (model.chassis_weight_N * (g.chassis_cg_x - xA)
            - (g.A0[0] - xA) * F_A0[..., 1] + (g.A0[1] - yA) * F_A0[..., 0]
            - (g.B0[0] - xA) * F_B0[..., 1] + (g.B0[1] - yA) * F_B0[..., 0]) / g.arm_jacks_m


def jack_rear_dalembert(model: CraneModel, *bodies: MassPoints):
    """A F_A = F_C C − Σ m[(x − x_B)(g + ÿ) − (y − y_B) ẍ] − Σ J θ̈ over all moving masses."""
    g = model.geometry
    H = sum(b.inertia_weight_moment(g.jack_front, model.gravity_term) for b in bodies)
    return (model.chassis_moment_Nm - H) / g.arm_jacks_m


def jack_rear_from_invariants(model: CraneModel, th, thd, thdd, eta, etad, etadd, load_r, load_a,
                              load_mass, wind_factor=None):
    """F_A by d'Alembert with the boom's time-invariant mass integrals instead of its mass cloud.

    The boom's inertia-plus-weight moment about the tipping edge B splits into
    (A0 − B) × Σ m (a + g ŷ)  and  Σ (r − A0) × m (a + g ŷ); in n¹ with q = q0 + Φη:
      Σ m a¹ = P η̈ + 2θ̇ J P η̇ + (θ̈ J − θ̇²)(S + P η),
      Σ m q × a¹ = bᵀη̈ − ηᵀGη̈ + 2θ̇ (c + Mη)·η̇ + θ̈ (I₀ + 2 c·η + ηᵀMη),
    (P = Σ m Φ, S = (Σ m s, 0), I₀ = Σ m s²). Much cheaper than the cloud (used by sweeps);
    the tests check it against :func:`jack_rear_dalembert`. Second order: the foreshortening
    terms are polynomials of degree 4 in η over the cloud; the boom's moment is then summed
    over its mass cloud (:func:`~flexcrane_cli.geometry.stations`; the rest stays the same).

    Load cases (docs/load_cases.md): γ of a tilted stand for g ŷ; ``wind_factor`` (q(t)/q at
    the steps, None: still air) adds the drag on the load and on the boom's cloud.
    """
    b = model.boom
    geo = model.geometry
    g = model.gravity_term
    nt = len(th)
    bw = lw = None
    if wind_factor is not None:
        bw = wind_force_points(model, th, wind_factor)
        lw = load_wind_force(model, load_mass, wind_factor, nt)
    if b.second_order or bw is not None:
        B = np.asarray(geo.jack_front)
        H = boom_points(model, rot(th), th, thd, thdd, eta, etad, etadd, bw).inertia_weight_moment(B, g)
        lk = geo.linkage_rates(th, thd, thdd)
        for pts in (bracket_points(model, rot(th), thd, thdd), cylinder_points(model, lk),
                    load_points(load_r, np.zeros((nt, 2)), load_a, load_mass, lw)):
            H = H + pts.inertia_weight_moment(B, g)
        return (model.chassis_moment_Nm - H) / geo.arm_jacks_m
    gv = _gravity(g)
    P = np.stack([b.p_x, b.p_y])  # (2, n)
    S = np.array([b.first_moment_kg_m, 0.0])
    Pe, Ped, Pedd = eta @ P.T, etad @ P.T, etadd @ P.T
    w, wd = thd[:, None], thdd[:, None]
    lin1 = Pedd + 2 * w * _j(Ped) + wd * _j(S + Pe) - w**2 * (S + Pe)  # Σ m a¹
    c, s = np.cos(th), np.sin(th)
    lin = np.stack([c * lin1[:, 0] - s * lin1[:, 1], s * lin1[:, 0] + c * lin1[:, 1]], -1)
    force = lin + gv * b.mass_kg  # Σ m (a + g ŷ), world
    Me = eta @ b.mass_modal.T
    ang = (etadd @ b.b - np.einsum("ti,ij,tj->t", eta, b.gyro, etadd)
           + 2 * thd * ((b.c + Me) * etad).sum(-1)
           + thdd * (b.inertia_A0_kg_m2 + 2 * eta @ b.c + (eta * Me).sum(-1)))
    qx = b.first_moment_kg_m + Pe[:, 0]  # Σ m q (n¹)
    qy = Pe[:, 1]
    if gv[0] == 0.0:
        ang = ang + gv[1] * (c * qx - s * qy)  # weight moment about A0
    else:  # (R q) × γ on a tilted stand
        ang = ang + gv[1] * (c * qx - s * qy) - gv[0] * (s * qx + c * qy)
    A0 = np.asarray(geo.A0)
    B = np.asarray(geo.jack_front)
    H = cross2(np.broadcast_to(A0 - B, (nt, 2)), force) + ang
    # the rigid bodies and the load, as mass points (cheap)
    lk = geo.linkage_rates(th, thd, thdd)
    for pts in (bracket_points(model, rot(th), thd, thdd), cylinder_points(model, lk),
                load_points(load_r, np.zeros((nt, 2)), load_a, load_mass, lw)):
        H = H + pts.inertia_weight_moment(B, g)
    return (model.chassis_moment_Nm - H) / geo.arm_jacks_m
