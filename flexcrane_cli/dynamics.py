"""Equations of motion in the independent coordinates (docs/model.md §5).

The piston speed (19) prescribes the luffing linkage completely: θ(t), θ̇, θ̈ of the boom frame
and the motion of bodies 2–4 follow from kinematics alone (:mod:`kinematics`). What is left free
are the boom's modal coordinates η and the load swing φ. Kane's equations, projected on the
partial velocities of η̇ and φ̇, give (floating frame, n¹ components, J = 90° rotation)

  boom:  M η̈ + (2θ̇G + D) η̇ + (K − θ̇² M + θ̈ G) η = −θ̈ b + θ̇² c − g (sin θ P_x + cos θ P_y)
                                                    + Φ_Cᵀ Rᵀ F_rope
  load:  p = C + ℓ(t) e(φ),  e = (sin φ, −cos φ):  m_L ℓ e_t · (p̈ + g ŷ) = 0

with the rope force on the boom F_rope = −m_L (p̈ + g ŷ). Both are assembled into one
(n + 1)-square system A(t, x) ẍ = f(t, x, ẋ); the multipliers of the constraints are
recovered afterwards from Newton–Euler balances (:mod:`forces`).
Everything here is vectorised over leading axes (time steps, or hook loads).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .model import CraneModel
from .motion import PistonMotion


@dataclass(frozen=True)
class Drive:
    """The prescribed rheonomic motion: boom angle and rope length as functions of time."""

    model: CraneModel
    motion: PistonMotion
    theta_start: float

    def boom(self, t):
        """θ, θ̇, θ̈ of the boom frame at times t."""
        s, sd, sdd = self.motion(t)
        return self.model.geometry.boom_rates_from_stroke(s, sd, sdd, self.theta_start)

    def at(self, t: float) -> tuple[float, float, float, float, float, float]:
        """θ, θ̇, θ̈, ℓ, ℓ̇, ℓ̈ at one time, in plain floats (the integrator's fast path)."""
        th, thd, thdd = self.model.geometry.boom_rates_scalar(*self.motion.at(t), self.theta_start)
        g = self.model.geometry
        L = g.tip_station
        c, s = math.cos(th), math.sin(th)
        return (th, thd, thdd, g.A0[1] + L * s - self.model.rope_anchor_height_m,
                L * c * thd, L * (c * thdd - s * thd * thd))

    def rope(self, theta, theta_dot, theta_ddot):
        """ℓ, ℓ̇, ℓ̈: rope length keeping the load height (paper assumption 5, docs/model.md §4)."""
        g = self.model.geometry
        L = g.tip_station
        y_c = g.A0[1] + L * np.sin(theta)
        ell = y_c - self.model.rope_anchor_height_m
        ell_d = L * np.cos(theta) * theta_dot
        ell_dd = L * (np.cos(theta) * theta_ddot - np.sin(theta) * theta_dot**2)
        return ell, ell_d, ell_dd


def _j(v):
    """J v: rotate 2-vectors (last axis) by +90°."""
    return np.stack([-v[..., 1], v[..., 0]], -1)


@dataclass
class EquationsOfMotion:
    """Right-hand side of the reduced equations for one or many hook-load masses.

    ``load_mass`` may be an array (a batch of hook loads integrated together: state is then
    (n_loads, 2 (n + 1)) flattened).
    """

    model: CraneModel
    drive: Drive
    load_mass: np.ndarray

    def __post_init__(self):
        self.load_mass = np.atleast_1d(np.asarray(self.load_mass, float))
        b = self.model.boom
        self.n = b.n_modes
        self.tip0 = np.array([self.model.geometry.tip_station, 0.0])
        self.n_eval = 0  # right-hand-side evaluations
        self.n_steps = 0  # set by the integrator
        # time-invariant parts of the fast path, per hook load: A11 = M + m_L Φ_Cᵀ Φ_C and
        # the matrices of the boom's linear terms
        pc = b.phi_tip
        self._A11_inv = np.linalg.inv(b.mass_modal + self.load_mass[:, None, None] * (pc.T @ pc))
        self._ops = (b.gyro, b.mass_modal, b.stiffness_modal, b.damping_modal)

    def accelerations(self, t, q, qd, load_mass=None, kin=None):
        """(η̈, φ̈) and intermediate kinematics for coordinates q = (η, φ), speeds qd.

        q, qd: (..., n + 1); ``load_mass`` broadcasts against q.shape[:-1] (default: the
        batch of this object). Returns (qdd, parts): parts holds θ and ℓ with their rates,
        the load acceleration p̈ and the rope direction (n¹) and the tip position q_C (n¹).
        """
        b = self.model.boom
        n = self.n
        g = self.model.gravity
        if kin is None:
            th, thd, thdd = self.drive.boom(t)
            ell, elld, elldd = self.drive.rope(th, thd, thdd)
        else:
            th, thd, thdd, ell, elld, elldd = kin
        shape = q.shape[:-1]
        mL = np.broadcast_to(self.load_mass if load_mass is None else load_mass, shape)
        th, thd, thdd, ell, elld, elldd = (np.broadcast_to(v, shape)[..., None]
                                            for v in (th, thd, thdd, ell, elld, elldd))
        eta, phi = q[..., :n], q[..., n]
        etad, phid = qd[..., :n], qd[..., n:]
        # rope direction in n¹: e¹ = Rᵀ e, e = (sin φ, −cos φ); e_t = de/dφ
        rel = phi[..., None] - th
        e1 = np.concatenate([np.sin(rel), -np.cos(rel)], -1)
        et1 = np.concatenate([np.cos(rel), np.sin(rel)], -1)
        ghat1 = np.concatenate([np.sin(th), np.cos(th)], -1)  # Rᵀ ŷ
        qC = self.tip0 + eta @ b.phi_tip.T  # tip in n¹
        vC_rel = etad @ b.phi_tip.T
        # load acceleration less the η̈, φ̈ terms, in n¹
        a0 = (2 * thd * _j(vC_rel) + thdd * _j(qC) - thd**2 * qC
              + elldd * e1 + 2 * elld * phid * et1 - ell * phid**2 * e1)
        w = a0 + g * ghat1
        # boom: inertia coupling with the frame, elastic, damping and gravity forces
        f_eta = -(2 * thd * (etad @ b.gyro.T) + thdd * (b.b + eta @ b.gyro.T)
                  - thd**2 * (b.c + eta @ b.mass_modal.T))
        f_eta = f_eta - eta @ b.stiffness_modal.T - etad @ b.damping_modal.T
        f_eta = f_eta - g * (np.sin(th) * b.p_x + np.cos(th) * b.p_y)
        m1 = mL[..., None]
        A = np.empty(shape + (n + 1, n + 1))
        A[..., :n, :n] = b.mass_modal + m1[..., None] * (b.phi_tip.T @ b.phi_tip)
        coup = (et1 @ b.phi_tip) * (ell * m1)
        A[..., :n, n] = coup
        A[..., n, :n] = coup
        A[..., n, n] = mL * ell[..., 0] ** 2
        f = np.empty(shape + (n + 1,))
        f[..., :n] = f_eta - (w @ b.phi_tip) * m1
        f[..., n] = -mL * ell[..., 0] * (et1 * w).sum(-1)
        qdd = np.linalg.solve(A, f[..., None])[..., 0]
        p_dd1 = a0 + qdd[..., :n] @ b.phi_tip.T + ell * qdd[..., n:] * et1
        parts = dict(theta=th[..., 0], theta_dot=thd[..., 0], theta_ddot=thdd[..., 0],
                     ell=ell[..., 0], ell_dot=elld[..., 0], ell_ddot=elldd[..., 0],
                     load_acc_n1=p_dd1, e1=e1, tip_n1=qC)
        return qdd, parts

    def rhs(self, t, x):
        """First-order form for scipy: x = (q, q̇), one hook load (block elimination of
        A ẍ = f with the constant A11⁻¹; same equations as :meth:`accelerations`)."""
        if len(self.load_mass) > 1:
            return self.rhs_batch(t, x)
        self.n_eval += 1
        n = self.n
        b = self.model.boom
        g = self.model.gravity
        mL = self.load_mass[0]
        th, thd, thdd, ell, elld, elldd = self.drive.at(t)
        eta, phi, etad, phid = x[:n], x[n], x[n + 1:2 * n + 1], x[2 * n + 1]
        sr, cr = math.sin(phi - th), math.cos(phi - th)
        sth, cth = math.sin(th), math.cos(th)
        pc = b.phi_tip
        qCx, qCy = self.tip0[0] + pc[0] @ eta, pc[1] @ eta
        vCx, vCy = pc[0] @ etad, pc[1] @ etad
        wx = (-2 * thd * vCy - thdd * qCy - thd * thd * qCx + elldd * sr
              + 2 * elld * phid * cr - ell * phid * phid * sr + g * sth)
        wy = (2 * thd * vCx + thdd * qCx - thd * thd * qCy - elldd * cr
              + 2 * elld * phid * sr + ell * phid * phid * cr + g * cth)
        G, M, K, D = self._ops
        f_eta = (-(2 * thd) * (G @ etad) - D @ etad - K @ eta - thdd * (G @ eta)
                 + (thd * thd) * (M @ eta) - thdd * b.b + (thd * thd) * b.c
                 - g * (sth * b.p_x + cth * b.p_y) - mL * (wx * pc[0] + wy * pc[1]))
        coup = (mL * ell) * (cr * pc[0] + sr * pc[1])
        f_phi = -mL * ell * (cr * wx + sr * wy)
        Ainv = self._A11_inv[0]
        y1 = Ainv @ f_eta
        u = Ainv @ coup
        phidd = (f_phi - coup @ y1) / (mL * ell * ell - coup @ u)
        out = np.empty_like(x)
        out[:n + 1] = x[n + 1:]
        out[n + 1:2 * n + 1] = y1 - u * phidd
        out[2 * n + 1] = phidd
        return out

    def rhs_batch(self, t, x):
        """First-order form for a batch of hook loads: x = (q, q̇) per load, flattened.

        The drive is shared; the loads differ in m_L only. Same block elimination as :meth:`rhs`.
        """
        self.n_eval += 1
        n = self.n
        m = n + 1
        b = self.model.boom
        g = self.model.gravity
        mL = self.load_mass
        X = x.reshape(len(mL), 2 * m)
        th, thd, thdd, ell, elld, elldd = self.drive.at(t)
        eta, phi, etad, phid = X[:, :n], X[:, n], X[:, m:m + n], X[:, m + n]
        rel = phi - th
        sr, cr = np.sin(rel), np.cos(rel)
        sth, cth = math.sin(th), math.cos(th)
        pc = b.phi_tip
        qC = eta @ pc.T
        qCx, qCy = qC[:, 0] + self.tip0[0], qC[:, 1]
        vC = etad @ pc.T
        ph2 = ell * phid * phid
        wx = (-2 * thd * vC[:, 1] - thdd * qCy - thd * thd * qCx + elldd * sr
              + 2 * elld * phid * cr - ph2 * sr + g * sth)
        wy = (2 * thd * vC[:, 0] + thdd * qCx - thd * thd * qCy - elldd * cr
              + 2 * elld * phid * sr + ph2 * cr + g * cth)
        G, M, K, D = self._ops
        f_eta = (eta @ (thd * thd * M - K - thdd * G).T - etad @ (2 * thd * G + D).T
                 + (thd * thd * b.c - thdd * b.b - g * (sth * b.p_x + cth * b.p_y))
                 - mL[:, None] * (wx[:, None] * pc[0] + wy[:, None] * pc[1]))
        coup = (mL * ell)[:, None] * (cr[:, None] * pc[0] + sr[:, None] * pc[1])
        f_phi = -mL * ell * (cr * wx + sr * wy)
        y1 = np.einsum("lij,lj->li", self._A11_inv, f_eta)
        u = np.einsum("lij,lj->li", self._A11_inv, coup)
        phidd = (f_phi - (coup * y1).sum(1)) / (mL * ell * ell - (coup * u).sum(1))
        out = np.empty_like(X)
        out[:, :m] = X[:, m:]
        out[:, m:m + n] = y1 - u * phidd[:, None]
        out[:, m + n] = phidd
        return out.ravel()

    def jac_sparsity(self):
        """Block-diagonal sparsity of the batched Jacobian (loads are independent)."""
        from scipy.sparse import block_diag

        k = 2 * (self.n + 1)
        return block_diag([np.ones((k, k))] * len(self.load_mass), format="csr")


def static_equilibrium(model: CraneModel, theta: float, load_mass) -> np.ndarray:
    """η of the boom at rest at angle θ under gravity and the hook load (rope vertical).

    K η = −g (sin θ P_x + cos θ P_y) − m_L g Φ_Cᵀ Rᵀ ŷ.
    """
    b = model.boom
    if b.n_modes == 0:
        return np.zeros((np.size(load_mass), 0))
    g = model.gravity
    ghat1 = np.array([np.sin(theta), np.cos(theta)])
    mL = np.atleast_1d(np.asarray(load_mass, float))
    f = -g * (ghat1 @ np.stack([b.p_x, b.p_y])) - (mL[:, None] * g) * (ghat1 @ b.phi_tip)
    return np.linalg.solve(b.stiffness_modal, f.T).T
