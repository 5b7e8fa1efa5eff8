"""Constraint forces, jack reaction and energy from a solved motion (MODEL.md §5, §6).

Given θ(t) and the solved η, φ with their rates and accelerations, every material point's
acceleration is known. The multipliers of the joints follow from Newton–Euler balances:

* cylinder assembly (bodies 3, 4 and the oil; internal piston force and sliding contact
  cancel), moments about B0:  (D − B0) × F_D = H_cyl(B0);
* boom + bracket (bodies 1, 2; internal sliding joint and elastic forces cancel), moments
  about A0:  (D − A0) × (−F_D) + (C − A0) × F_rope = H_up(A0);

with H_X(O) = Σ (r − O) × m (a + g ŷ) + Σ J α the inertia-plus-weight moment. That fixes the
force F_D of body 2 on body 3 at D. Then the piston force (multiplier of eq. 19, pushing the
piston out) from body 3 along the axis, and the forces exerted on the chassis at A0 and B0.
The hydraulic force acts between piston and cylinder, so its reaction reaches the chassis
through B0. F_A follows from equation (21); :func:`jack_rear_dalembert` computes it a second
way, from the moment of all inertia and weight forces about the tipping edge.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .kinematics import rot
from .model import CraneModel


def cross2(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _j(v):
    return np.stack([-v[..., 1], v[..., 0]], -1)


def _apply(R, v):
    return np.einsum("...ij,...j->...i", R, v)


@dataclass
class MassPoints:
    """Moving masses at one set of time steps: position, velocity, acceleration (n frame),
    mass; and rigid rotary inertias J with their angular velocity and acceleration."""

    r: np.ndarray  # (nt, k, 2)
    v: np.ndarray
    a: np.ndarray
    m: np.ndarray  # (nt, k) or (k,)
    J: np.ndarray  # (nt, k)
    omega: np.ndarray
    alpha: np.ndarray

    def inertia_weight_moment(self, origin, g):
        """H(O) = Σ (r − O) × m (a + g ŷ) + Σ J α, per time step."""
        f = self.m[..., None] * (self.a + np.array([0.0, g]))
        return cross2(self.r - np.asarray(origin), f).sum(-1) + (self.J * self.alpha).sum(-1)

    def inertia_weight_force(self, g):
        return (self.m[..., None] * (self.a + np.array([0.0, g]))).sum(-2)

    def kinetic_energy(self):
        return 0.5 * (self.m * (self.v**2).sum(-1)).sum(-1) + 0.5 * (self.J * self.omega**2).sum(-1)

    def potential_energy(self, g):
        return g * (self.m * self.r[..., 1]).sum(-1)


def _stack(*parts: MassPoints) -> MassPoints:
    """Concatenate mass-point sets along the point axis (all arrays already (nt, k, ...))."""
    return MassPoints(*(np.concatenate([getattr(p, f) for p in parts], axis=1)
                        for f in ("r", "v", "a", "m", "J", "omega", "alpha")))


def moving_masses(model: CraneModel, th, thd, thdd, eta, etad, etadd, load_r, load_v, load_a,
                  load_mass, include_oil=True):
    """Mass points of every moving body at each time step: (upper, cylinder, load)."""
    b = model.boom
    geo = model.geometry
    nt = len(th)
    R = rot(th)
    A0 = np.asarray(geo.A0)
    B0 = np.asarray(geo.B0)
    zeros = np.zeros((nt, 1))
    # body 1: the mass cloud of the boom, q_g = q0_g + Φ_g η
    q = np.stack([b.fe.cloud_s, np.zeros_like(b.fe.cloud_s)], -1) + np.einsum("gck,tk->tgc", b.phi_cloud, eta)
    qd = np.einsum("gck,tk->tgc", b.phi_cloud, etad)
    qdd = np.einsum("gck,tk->tgc", b.phi_cloud, etadd)
    w, wd = thd[:, None, None], thdd[:, None, None]
    v1 = w * _j(q) + qd
    a1 = qdd + 2 * w * _j(qd) + wd * _j(q) - w**2 * q
    ng = len(b.fe.cloud_m)
    boom = MassPoints(A0 + _apply(R[:, None], q), _apply(R[:, None], v1), _apply(R[:, None], a1),
                      np.tile(b.fe.cloud_m, (nt, 1)), np.zeros((nt, ng)),
                      np.zeros((nt, ng)), np.zeros((nt, ng)))
    # body 2: rigid with n¹, centroid along A0→D
    ang = model.bracket_angle_rad
    rb = model.bracket.centroid_m * np.array([np.cos(ang), np.sin(ang)])
    rb_t = np.broadcast_to(rb, (nt, 2))
    bracket = MassPoints((A0 + _apply(R, rb_t))[:, None],
                         _apply(R, thd[:, None] * _j(rb_t))[:, None],
                         _apply(R, thdd[:, None] * _j(rb_t) - thd[:, None] ** 2 * rb_t)[:, None],
                         np.full((nt, 1), model.bracket.mass_kg), np.full((nt, 1), model.bracket.inertia_kg_m2),
                         thd[:, None], thdd[:, None])
    # bodies 3, 4 and the oil on the cylinder line B0–D
    lk = geo.linkage_rates(th, thd, thdd)
    s, sd, sdd = lk["s"], lk["s_dot"], lk["s_ddot"]
    bd, bdd, e, n = lk["beta_dot"], lk["beta_ddot"], lk["e"], lk["n"]

    def on_axis(x, xd, xdd):
        r = B0 + x[:, None] * e
        v = xd[:, None] * e + (x * bd)[:, None] * n
        a = (xdd - x * bd**2)[:, None] * e + (x * bdd + 2 * xd * bd)[:, None] * n
        return r, v, a

    x3 = s - geo.piston_length + model.piston.centroid_m
    r3, v3, a3 = on_axis(x3, sd, sdd)
    x4 = np.full(nt, model.cylinder.centroid_m)
    r4, v4, a4 = on_axis(x4, np.zeros(nt), np.zeros(nt))
    s_head = s - geo.piston_length
    m_oil = (model.oil_density * model.oil_area_m2 * s_head) if include_oil else np.zeros(nt)
    J_oil = m_oil * (3 * model.oil_radius_m**2 + s_head**2) / 12.0
    ro, vo, ao = on_axis(s_head / 2, np.zeros(nt), np.zeros(nt))  # oil turns with the tube
    cyl = MassPoints(np.stack([r3, r4, ro], 1), np.stack([v3, v4, vo], 1), np.stack([a3, a4, ao], 1),
                     np.stack([np.full(nt, model.piston.mass_kg), np.full(nt, model.cylinder.mass_kg),
                               m_oil], 1),
                     np.stack([np.full(nt, model.piston.inertia_kg_m2),
                               np.full(nt, model.cylinder.inertia_kg_m2), J_oil], 1),
                     np.stack([bd] * 3, 1), np.stack([bdd] * 3, 1))
    load = MassPoints(load_r[:, None], load_v[:, None], load_a[:, None],
                      np.broadcast_to(np.asarray(load_mass, float), (nt,))[:, None],
                      zeros, zeros, zeros)
    upper = _stack(boom, bracket)
    return upper, cyl, load, lk


def joint_forces(model: CraneModel, upper: MassPoints, cyl: MassPoints, load: MassPoints, lk,
                 theta, tip_r):
    """Piston force, force F_D of body 2 on 3, rope force on the boom, and the forces that
    boom + bracket (at A0) and cylinder (at B0) exert on the chassis. All (nt, ...) arrays."""
    g = model.gravity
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
    piston_force = m3 * ((cyl.a[:, 0] + np.array([0.0, g])) * e).sum(-1) - (F_D * e).sum(-1)
    F_B0 = F_D - cyl.inertia_weight_force(g)
    F_A0 = -upper.inertia_weight_force(g) - F_D + F_rope
    return dict(piston_force=piston_force, F_D=F_D, F_rope=F_rope, F_A0=F_A0, F_B0=F_B0)


def jack_rear_eq21(model: CraneModel, F_A0, F_B0):
    """F_A = (1/A)(−F_A01 A1 − F_A02 A2 − F_B01 B1 − F_B02 B2 + F_C C), equation (21)."""
    g = model.geometry
    return (-F_A0[..., 0] * g.arm_A1_m - F_A0[..., 1] * g.arm_A2_m - F_B0[..., 0] * g.arm_B1_m
            - F_B0[..., 1] * g.arm_B2_m + model.chassis_weight_N * g.arm_chassis_m) / g.arm_jacks_m


def jack_rear_dalembert(model: CraneModel, *bodies: MassPoints):
    """A F_A = F_C C − Σ m[(x − x_B)(g + ÿ) − (y − y_B) ẍ] − Σ J θ̈ over all moving masses."""
    g = model.geometry
    H = sum(b.inertia_weight_moment(g.jack_front, model.gravity) for b in bodies)
    return (model.chassis_weight_N * g.arm_chassis_m - H) / g.arm_jacks_m
