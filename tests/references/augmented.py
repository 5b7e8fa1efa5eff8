"""Augmented constrained-multiplier form of the crane dynamics (paper section 3, eq. 4–19).

An independent second solution path, used to cross-check the reduced solver
(:mod:`dynamics`, :mod:`forces`, :mod:`simulate`), which it does not use. Every body gets
absolute coordinates, the joints and the prescribed piston motion are constraints, and

    M q̈ + Φ_qᵀ λ = Q + F,      Φ_q q̈ = γ − 2α (Φ_q q̇ + Φ_t) − β² Φ

(paper eq. 6 with the derivative of eq. 4, Baumgarte-stabilised) is solved for the
accelerations q̈ and the multipliers λ at every evaluation. Drift is removed in addition by
coordinate projection (positions onto Φ = 0, velocities onto Φ_q q̇ = −Φ_t) at the end of
every integration segment.

Coordinates q (all in the fixed frame n):

* body 1, boom:        ξ¹ (frame origin, at A0), θ¹ (frame angle), η (modal coordinates);
  a point of the mass cloud is at ξ¹ + R(θ¹)(q0_g + Φ_g η), velocity V_g q̇¹ with the
  influence matrix V_g = [I, R J q_g, R Φ_g] (eq. 3), M¹ = Σ m_g V_gᵀ V_g (eq. 8) and the
  quadratic-velocity vector Q¹ = −Σ m_g V_gᵀ (V̇_g q̇¹) (eq. 9);
* body 2, bracket rod: ξ² (at A0), θ² (its frame coincides with n¹ when θ² = θ¹; D at
  ``eye_local``);
* body 3, piston + rod: ξ³ (at the piston head B), θ³ (axis B → D; D at (BD, 0));
* body 4, cylinder:    ξ⁴ (at B0), θ⁴ (axis B0 → D); the oil column (mass ρ A s_B, centre at
  s_B/2, s_B = |B0B| from the state) is part of body 4 and moves rigidly with it: its mass
  properties are updated with s_B, without a Ṁ q̇ term (the production model's convention);
* load:                p (a point mass m_L = W/g).

Second-order boom (``boom.theory = second_order``, docs/second_order.md): every cloud
point and the tip also move along the boom axis by the foreshortening u_g = −½ ηᵀG_gη, so
q_g = q0_g + Φ_gη + e_x u_g, the η-columns of V_g become R B_g with B_g = Φ_g − e_x (G_gη)ᵀ and
V̇_g q̇ gains −R e_x η̇ᵀG_gη̇; M and Q are then summed over the mass cloud
(:meth:`AugmentedSystem.mass_forces_cloud`), the rope constraint uses the same tip kinematics.
These equations share only the kinematics G_g with the reduced solver, not its algebra.

Constraints Φ(q, t) = 0 (rows, in this order; the paper's equation numbers):

  0–1   ξ¹ − A0                         pivot A0, body 1          (12)
  2–3   ξ² − A0                         pivot A0, body 2          (12)
  4–5   ξ⁴ − B0                         pivot B0, body 4          (12)
  6     θ¹ + Ψ_A η − θ²                 sliding joint A, rotation (14)
  7–8   ξ² + R² d² − ξ³ − R³ d³         revolute D                (15)
  9     θ³ − θ⁴                         sliding joint B, rotation (16)
  10    n⁴ · (ξ³ − ξ⁴)                  sliding joint B, transverse (17)
  11    e⁴ · (ξ³ − ξ⁴) − (s(t) − BD)    prescribed piston extension (19), RELATIVE 3–4
  12    |p − C| − ℓ(t)                  rope of rheonomic length (load on the tip C)

The transverse equation of the sliding joint at A (13) is linearly dependent on rows 0–3 and
6 (the concurrent pivots at A0, paper section 3); it is dropped (:func:`AugmentedSystem.
constraint_A_transverse` gives it, for the rank check).

Physical meaning of the multipliers (force of a body ON the chassis = +λ of its pivot):
F_A0 = λ₀₋₁ + λ₂₋₃, F_B0 = λ₄₋₅, piston force (pushing the piston out) = −λ₁₁,
rope tension = +λ₁₂.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from flexcrane_cli.model.crane import CraneModel
from flexcrane_cli.dynamics.motion import luffing_motion

KN = 1000.0
_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # +90° rotation
_I2 = np.eye(2)

# constraint rows measured in metres (the others, 6 and 9, in radians)
LENGTH_ROWS = np.array([0, 1, 2, 3, 4, 5, 7, 8, 10, 11, 12])
ANGLE_ROWS = np.array([6, 9])
N_CONSTRAINTS = 13


def _rot(th: float) -> np.ndarray:
    c, s = math.cos(th), math.sin(th)
    return np.array([[c, -s], [s, c]])


@dataclass
class RigidPart:
    """A rigid mass attached to a body frame: mass, centroid in the body frame, J about it."""

    mass: float
    centroid: np.ndarray
    inertia: float


@dataclass
class AugmentedSystem:
    """The crane as a constrained multibody system in absolute coordinates.

    ``stroke(t)`` -> (s, ṡ, s̈): the prescribed |B0D|; ``rope(t)`` -> (ℓ, ℓ̇, ℓ̈).
    """

    model: CraneModel
    stroke: object
    rope: object
    load_mass: float
    include_oil: bool = True
    baumgarte: tuple[float, float] = (20.0, 20.0)  # α, β (1/s)
    n_eval: int = field(default=0, init=False)

    def __post_init__(self):
        m, b, geo = self.model, self.model.boom, self.model.geometry
        self.n = n = b.n_modes
        # index layout
        self.o1 = 0
        self.o2 = 3 + n
        self.o3 = self.o2 + 3
        self.o4 = self.o3 + 3
        self.o5 = self.o4 + 3
        self.nq = self.o5 + 2
        # body 1: the mass cloud
        self.cm = np.asarray(b.fe.cloud_m, float)
        self.q0 = np.stack([b.fe.cloud_s, np.zeros_like(b.fe.cloud_s)], -1)
        self.Phi = np.asarray(b.phi_cloud, float).reshape(len(self.cm), 2, n)
        self.K = np.asarray(b.stiffness_modal, float).reshape(n, n)
        self.D = np.asarray(b.damping_modal, float).reshape(n, n)
        shapes = np.asarray(b.modes.shapes, float).reshape(b.fe.n_dof, n)
        n_dof = shapes.shape[0]
        ia = b.fe.interface_node
        self.phi_A = shapes[[3 * ia, 3 * ia + 1], :]  # (u, v) at A in n¹
        self.psi_A = shapes[3 * ia + 2, :]  # section rotation at A
        self.s_A = float(b.fe.s_nodes[ia])
        self.phi_C = shapes[[n_dof - 3, n_dof - 2], :]
        self.second_order = bool(b.second_order)
        self.G_cloud = np.asarray(b.fs_cloud, float).reshape(len(self.cm), n, n)
        self.G_C = np.asarray(b.fs_tip, float).reshape(n, n)
        self.qC0 = np.array([geo.tip_station, 0.0])
        # rigid bodies
        ang = m.bracket_angle_rad
        self.body2 = RigidPart(m.bracket.mass_kg,
                               m.bracket.centroid_m * np.array([math.cos(ang), math.sin(ang)]),
                               m.bracket.inertia_kg_m2)
        self.body3 = RigidPart(m.piston.mass_kg, np.array([m.piston.centroid_m, 0.0]),
                               m.piston.inertia_kg_m2)
        self.body4 = RigidPart(m.cylinder.mass_kg, np.array([m.cylinder.centroid_m, 0.0]),
                               m.cylinder.inertia_kg_m2)
        self.d2 = np.asarray(geo.eye_local, float)
        self.Lp = float(geo.piston_length)
        self.d3 = np.array([self.Lp, 0.0])
        self.A0 = np.asarray(geo.A0, float)
        self.B0 = np.asarray(geo.B0, float)
        self.g = float(m.gravity)
        self._mi = self._mass_integrals()

    # ------------------------------------------------------------------ slices
    def unpack(self, q):
        n, o2, o3, o4, o5 = self.n, self.o2, self.o3, self.o4, self.o5
        return dict(xi1=q[0:2], th1=q[2], eta=q[3:3 + n], xi2=q[o2:o2 + 2], th2=q[o2 + 2],
                    xi3=q[o3:o3 + 2], th3=q[o3 + 2], xi4=q[o4:o4 + 2], th4=q[o4 + 2],
                    p=q[o5:o5 + 2])

    def oil(self, q) -> RigidPart:
        """The oil column at the current piston-head distance s_B = e⁴·(ξ³ − ξ⁴)."""
        u = self.unpack(q)
        e4 = np.array([math.cos(u["th4"]), math.sin(u["th4"])])
        sB = float(e4 @ (u["xi3"] - u["xi4"]))
        m = self.model
        mo = m.oil_density * m.oil_area_m2 * sB if self.include_oil else 0.0
        return RigidPart(mo, np.array([sB / 2, 0.0]), mo * (3 * m.oil_radius_m**2 + sB**2) / 12.0)

    # ------------------------------------------------------------------ body 1
    def _boom_B(self, eta):
        """B_g = ∂q_g/∂η (n_g, 2, n): Φ_g, less e_x (G_gη)ᵀ for the second-order boom."""
        if not self.second_order:
            return self.Phi
        B = self.Phi.copy()
        B[:, 0, :] -= self.G_cloud @ eta
        return B

    def _boom_q(self, eta):
        qg = self.q0 + self.Phi @ eta  # (n_g, 2) in n¹
        if self.second_order:
            qg[:, 0] -= 0.5 * (self.G_cloud @ eta) @ eta
        return qg

    def _boom_cloud(self, th, eta):
        R = _rot(th)
        qg = self._boom_q(eta)
        ng = len(self.cm)
        V = np.empty((ng, 2, 3 + self.n))
        V[:, :, 0:2] = _I2
        V[:, :, 2] = (qg @ _J.T) @ R.T  # R J q_g
        V[:, :, 3:] = np.einsum("ab,gbk->gak", R, self._boom_B(eta))  # R B_g
        return R, qg, V

    # ------------------------------------------------------------------ mass, forces
    def mass_forces_cloud(self, q, qd):
        """M(q) and Q + F by direct summation over the mass cloud (eq. 3, 8, 9): the
        reference for :meth:`mass_forces`, which uses the time-invariant mass integrals."""
        n, nq = self.n, self.nq
        u, ud = self.unpack(q), self.unpack(qd)
        M = np.zeros((nq, nq))
        f = np.zeros(nq)
        gvec = np.array([0.0, -self.g])
        R, qg, V = self._boom_cloud(u["th1"], u["eta"])
        w = ud["th1"]
        i1 = slice(0, 3 + n)
        M[i1, i1] = np.einsum("g,gai,gaj->ij", self.cm, V, V)
        rel = self._boom_B(u["eta"]) @ ud["eta"]  # (n_g, 2) elastic velocity in n¹
        acc1 = -w * w * qg + 2 * w * rel @ _J.T
        if self.second_order:  # Ḃ_g η̇ = −e_x η̇ᵀG_gη̇
            acc1[:, 0] -= (self.G_cloud @ ud["eta"]) @ ud["eta"]
        acc_q = acc1 @ R.T  # V̇ q̇: centripetal + Coriolis (+ foreshortening rate), in n
        f[i1] = np.einsum("g,gai,ga->i", self.cm, V, gvec[None, :] - acc_q)
        f[3:3 + n] -= self.K @ u["eta"] + self.D @ ud["eta"]
        for o, th, parts in ((self.o2, u["th2"], (self.body2,)), (self.o3, u["th3"], (self.body3,)),
                             (self.o4, u["th4"], (self.body4, self.oil(q)))):
            Rk = _rot(th)
            wk = qd[o + 2]
            sl = slice(o, o + 3)
            for part in parts:
                rc = Rk @ part.centroid
                Vc = np.empty((2, 3))
                Vc[:, :2] = _I2
                Vc[:, 2] = _J @ rc
                M[sl, sl] += part.mass * Vc.T @ Vc
                M[o + 2, o + 2] += part.inertia
                f[sl] += part.mass * Vc.T @ (gvec + wk * wk * rc)
        o5 = self.o5
        M[o5:o5 + 2, o5:o5 + 2] = self.load_mass * _I2
        f[o5:o5 + 2] += self.load_mass * gvec
        return M, f

    def _mass_integrals(self):
        """Time-invariant mass integrals of the boom (the space-dependent terms of (8), (9)
        separated): m, S0 = Σ m q0, P = Σ m Φ, I0 = Σ m |q0|², a = Σ m Φᵀ q0,
        bJ = Σ m Φᵀ J q0, GJ = Σ m Φᵀ J Φ, Mηη = Σ m Φᵀ Φ."""
        m, q0, Phi = self.cm, self.q0, self.Phi
        JPhi = np.einsum("ab,gbk->gak", _J, Phi)
        return dict(m=float(m.sum()), S0=m @ q0, P=np.einsum("g,gak->ak", m, Phi),
                    I0=float(m @ (q0 * q0).sum(-1)), a=np.einsum("g,gak,ga->k", m, Phi, q0),
                    bJ=np.einsum("g,gak,ga->k", m, Phi, q0 @ _J.T),
                    GJ=np.einsum("g,gai,gaj->ij", m, Phi, JPhi),
                    Mee=np.einsum("g,gai,gaj->ij", m, Phi, Phi))

    def _rigid(self, M, f, o, th, w, mass, S, J_O):
        """Add a rigid body with origin coordinates at o: mass, first moment S (body frame)
        and moment of inertia J_O about the frame origin."""
        c, sn = math.cos(th), math.sin(th)
        rx, ry = c * S[0] - sn * S[1], sn * S[0] + c * S[1]  # R S
        M[o, o] += mass
        M[o + 1, o + 1] += mass
        M[o, o + 2] -= ry
        M[o + 2, o] -= ry
        M[o + 1, o + 2] += rx
        M[o + 2, o + 1] += rx
        M[o + 2, o + 2] += J_O
        f[o] += w * w * rx
        f[o + 1] += w * w * ry - mass * self.g
        f[o + 2] -= self.g * rx

    def mass_forces(self, q, qd):
        """M(q) and Q + F (quadratic-velocity, gravity, elastic and damping forces)."""
        if self.second_order:
            return self.mass_forces_cloud(q, qd)
        n, nq, g = self.n, self.nq, self.g
        I = self._mi
        M = np.zeros((nq, nq))
        f = np.zeros(nq)
        eta, etad = q[3:3 + n], qd[3:3 + n]
        th, w = q[2], qd[2]
        R = _rot(th)
        # body 1, the boom (eq. 8, 9 with the invariants)
        Sq = I["S0"] + I["P"] @ eta  # Σ m q_g
        RJS = R @ (_J @ Sq)
        RP = R @ I["P"]
        aq = I["a"] + I["Mee"] @ eta  # Σ m Φᵀ q_g
        M[0, 0] = M[1, 1] = I["m"]
        M[0:2, 2] = M[2, 0:2] = RJS
        M[0:2, 3:3 + n] = RP
        M[3:3 + n, 0:2] = RP.T
        M[2, 2] = I["I0"] + 2 * I["a"] @ eta + eta @ I["Mee"] @ eta
        M[2, 3:3 + n] = M[3:3 + n, 2] = I["bJ"] + I["GJ"] @ eta
        M[3:3 + n, 3:3 + n] = I["Mee"]
        f[0:2] = R @ (w * w * Sq - 2 * w * (_J @ (I["P"] @ etad)))
        f[1] -= I["m"] * g
        f[2] = -2 * w * (aq @ etad) - g * RJS[1]
        f[3:3 + n] = (w * w * aq - 2 * w * (I["GJ"] @ etad) - g * (RP[1])
                      - self.K @ eta - self.D @ etad)
        # rigid bodies 2, 3, 4 (+ oil)
        for o, part in ((self.o2, self.body2), (self.o3, self.body3)):
            self._rigid(M, f, o, q[o + 2], qd[o + 2], part.mass, part.mass * part.centroid,
                        part.inertia + part.mass * (part.centroid @ part.centroid))
        b4, oil = self.body4, self.oil(q)
        o = self.o4
        self._rigid(M, f, o, q[o + 2], qd[o + 2], b4.mass + oil.mass,
                    b4.mass * b4.centroid + oil.mass * oil.centroid,
                    b4.inertia + b4.mass * (b4.centroid @ b4.centroid)
                    + oil.inertia + oil.mass * (oil.centroid @ oil.centroid))
        # the load
        o5 = self.o5
        M[o5, o5] = M[o5 + 1, o5 + 1] = self.load_mass
        f[o5 + 1] -= self.load_mass * g
        return M, f

    # ------------------------------------------------------------------ constraints
    def tip(self, q):
        u = self.unpack(q)
        R = _rot(u["th1"])
        qC = self.qC0 + self.phi_C @ u["eta"]
        if self.second_order:
            qC[0] -= 0.5 * u["eta"] @ self.G_C @ u["eta"]
        return u["xi1"] + R @ qC, R, qC

    def _tip_B(self, eta):
        if not self.second_order:
            return self.phi_C
        B = self.phi_C.copy()
        B[0] -= self.G_C @ eta
        return B

    def constraints(self, t, q, qd=None):
        """Φ (13,), Φ_q (13, nq), Φ_t (13,), γ (13,) [γ only if qd is given]."""
        n, nq = self.n, self.nq
        o2, o3, o4, o5 = self.o2, self.o3, self.o4, self.o5
        u = self.unpack(q)
        s, sd, sdd = self.stroke(t)
        ell, elld, elldd = self.rope(t)
        Phi = np.zeros(N_CONSTRAINTS)
        Cq = np.zeros((N_CONSTRAINTS, nq))
        Ct = np.zeros(N_CONSTRAINTS)
        gam = np.zeros(N_CONSTRAINTS)
        ud = self.unpack(qd) if qd is not None else None
        # pivots
        Phi[0:2] = u["xi1"] - self.A0
        Cq[0:2, 0:2] = _I2
        Phi[2:4] = u["xi2"] - self.A0
        Cq[2:4, o2:o2 + 2] = _I2
        Phi[4:6] = u["xi4"] - self.B0
        Cq[4:6, o4:o4 + 2] = _I2
        # sliding joint A: equal rotation (the section rotation of the boom at A)
        Phi[6] = u["th1"] + self.psi_A @ u["eta"] - u["th2"]
        Cq[6, 2] = 1.0
        Cq[6, 3:3 + n] = self.psi_A
        Cq[6, o2 + 2] = -1.0
        # revolute D
        R2, R3 = _rot(u["th2"]), _rot(u["th3"])
        rD2, rD3 = R2 @ self.d2, R3 @ self.d3
        Phi[7:9] = u["xi2"] + rD2 - u["xi3"] - rD3
        Cq[7:9, o2:o2 + 2] = _I2
        Cq[7:9, o2 + 2] = _J @ rD2
        Cq[7:9, o3:o3 + 2] = -_I2
        Cq[7:9, o3 + 2] = -_J @ rD3
        # sliding joint B
        Phi[9] = u["th3"] - u["th4"]
        Cq[9, o3 + 2] = 1.0
        Cq[9, o4 + 2] = -1.0
        e4 = np.array([math.cos(u["th4"]), math.sin(u["th4"])])
        n4 = np.array([-e4[1], e4[0]])
        dlt = u["xi3"] - u["xi4"]
        Phi[10] = n4 @ dlt
        Cq[10, o3:o3 + 2] = n4
        Cq[10, o4:o4 + 2] = -n4
        Cq[10, o4 + 2] = -(e4 @ dlt)
        # prescribed piston extension, relative between bodies 3 and 4
        Phi[11] = e4 @ dlt - (s - self.Lp)
        Cq[11, o3:o3 + 2] = e4
        Cq[11, o4:o4 + 2] = -e4
        Cq[11, o4 + 2] = n4 @ dlt
        Ct[11] = -sd
        # rope: |p − C| = ℓ(t)
        C, R1, qC = self.tip(q)
        wv = u["p"] - C
        rho = math.hypot(wv[0], wv[1])
        uv = wv / rho
        JC = np.zeros((2, 3 + n))
        JC[:, 0:2] = _I2
        JC[:, 2] = R1 @ (_J @ qC)
        BC = self._tip_B(u["eta"])
        JC[:, 3:] = R1 @ BC
        Phi[12] = rho - ell
        Cq[12, o5:o5 + 2] = uv
        Cq[12, 0:3 + n] = -uv @ JC
        Ct[12] = -elld
        if qd is not None:
            w2, w3, w4 = ud["th2"], ud["th3"], ud["th4"]
            gam[7:9] = rD2 * w2 * w2 - rD3 * w3 * w3
            dd = ud["xi3"] - ud["xi4"]
            gam[10] = 2 * w4 * (e4 @ dd) + w4 * w4 * (n4 @ dlt)
            gam[11] = -2 * w4 * (n4 @ dd) + w4 * w4 * (e4 @ dlt) + sdd
            w1 = ud["th1"]
            cC1 = -w1 * w1 * qC + 2 * w1 * (_J @ (BC @ ud["eta"]))
            if self.second_order:
                cC1[0] -= ud["eta"] @ self.G_C @ ud["eta"]
            cC = R1 @ cC1
            wd = ud["p"] - JC @ qd[0:3 + n]
            uw = uv @ wd
            gam[12] = uv @ cC - (wd @ wd - uw * uw) / rho + elldd
        return Phi, Cq, Ct, gam

    def constraint_A_transverse(self, q):
        """Row of the dropped equation (13): transverse relative displacement at A (value,
        Jacobian row). With the pivots at A0 it is a combination of rows 0–3 and 6."""
        n, o2 = self.n, self.o2
        u = self.unpack(q)
        R1, R2 = _rot(u["th1"]), _rot(u["th2"])
        qA1 = np.array([self.s_A, 0.0]) + self.phi_A @ u["eta"]
        rA2 = np.array([self.s_A, 0.0])
        e2 = R2[:, 0]
        n2 = R2[:, 1]
        dv = u["xi1"] + R1 @ qA1 - u["xi2"] - R2 @ rA2
        row = np.zeros(self.nq)
        row[0:2] = n2
        row[2] = n2 @ (R1 @ (_J @ qA1))
        row[3:3 + n] = n2 @ (R1 @ self.phi_A)
        row[o2:o2 + 2] = -n2
        row[o2 + 2] = -e2 @ dv - n2 @ (R2 @ (_J @ rA2))
        return float(n2 @ dv), row

    # ------------------------------------------------------------------ dynamics
    def solve(self, t, q, qd):
        """q̈, λ from [[M, Φ_qᵀ], [Φ_q, 0]] [q̈; λ] = [Q + F; γ − Baumgarte terms]."""
        M, f = self.mass_forces(q, qd)
        Phi, Cq, Ct, gam = self.constraints(t, q, qd)
        a, b = self.baumgarte
        rhs_c = gam - 2 * a * (Cq @ qd + Ct) - b * b * Phi
        nq, nc = self.nq, N_CONSTRAINTS
        A = np.zeros((nq + nc, nq + nc))
        A[:nq, :nq] = M
        A[:nq, nq:] = Cq.T
        A[nq:, :nq] = Cq
        sol = np.linalg.solve(A, np.concatenate([f, rhs_c]))
        return sol[:nq], sol[nq:], Cq

    def rhs(self, t, x):
        """x = (q, q̇, W_c, W_d): W_c the work of the constraint forces (the actuator and the
        winch), W_d the energy dissipated by the boom damping."""
        self.n_eval += 1
        nq = self.nq
        q, qd = x[:nq], x[nq:2 * nq]
        qdd, lam, Cq = self.solve(t, q, qd)
        etad = qd[3:3 + self.n]
        out = np.empty_like(x)
        out[:nq] = qd
        out[nq:2 * nq] = qdd
        out[2 * nq] = -lam @ (Cq @ qd)
        out[2 * nq + 1] = etad @ self.D @ etad
        return out

    # ------------------------------------------------------------------ projection
    def project(self, t, q, qd, tol=1e-13, max_iter=20):
        """Coordinate projection: Gauss–Newton minimum-norm correction of q onto Φ = 0,
        then q̇ onto Φ_q q̇ = −Φ_t."""
        q = np.array(q, float)
        for _ in range(max_iter):
            Phi, Cq, _, _ = self.constraints(t, q)
            if np.max(np.abs(Phi)) < tol:
                break
            q -= Cq.T @ np.linalg.solve(Cq @ Cq.T, Phi)
        Phi, Cq, Ct, _ = self.constraints(t, q)
        r = Cq @ qd + Ct
        qd = np.array(qd, float) - Cq.T @ np.linalg.solve(Cq @ Cq.T, r)
        return q, qd

    # ------------------------------------------------------------------ statics
    def rigid_guess(self, t, theta):
        """Coordinates of the undeformed crane at boom angle θ with a vertical rope."""
        q = np.zeros(self.nq)
        q[0:2] = self.A0
        q[2] = theta
        o2, o3, o4, o5 = self.o2, self.o3, self.o4, self.o5
        q[o2:o2 + 2] = self.A0
        q[o2 + 2] = theta
        D = self.A0 + _rot(theta) @ self.d2
        dv = D - self.B0
        beta = math.atan2(dv[1], dv[0])
        e = dv / np.hypot(*dv)
        q[o3:o3 + 2] = D - self.Lp * e
        q[o3 + 2] = beta
        q[o4:o4 + 2] = self.B0
        q[o4 + 2] = beta
        C = self.A0 + _rot(theta) @ self.qC0
        q[o5:o5 + 2] = C - np.array([0.0, self.rope(t)[0]])
        return q

    def static_equilibrium(self, t, theta_guess, tol=1e-10, max_iter=30):
        """Solve Q + F(q, 0) − Φ_qᵀ λ = 0, Φ(q, t) = 0 for (q, λ) by Newton's method
        (finite-difference Jacobian of the force terms). Returns q, λ."""
        nq, nc = self.nq, N_CONSTRAINTS
        q = self.project(t, self.rigid_guess(t, theta_guess), np.zeros(nq))[0]
        zero = np.zeros(nq)

        def residual(z):
            qq, lam = z[:nq], z[nq:]
            _, f = self.mass_forces(qq, zero)
            Phi, Cq, _, _ = self.constraints(t, qq)
            return np.concatenate([f - Cq.T @ lam, Phi])

        _, f0 = self.mass_forces(q, zero)
        Cq0 = self.constraints(t, q)[1]
        lam = np.linalg.lstsq(Cq0.T, f0, rcond=None)[0]
        z = np.concatenate([q, lam])
        scale = np.concatenate([np.ones(nq), np.full(nc, 1e-6)])
        for _ in range(max_iter):
            r = residual(z)
            Jm = np.empty((nq + nc, nq + nc))
            for j in range(nq + nc):
                h = 1e-7 if j < nq else 1.0
                zp, zm = z.copy(), z.copy()
                zp[j] += h
                zm[j] -= h
                Jm[:, j] = (residual(zp) - residual(zm)) / (2 * h)
            dz = np.linalg.solve(Jm, -r)
            z = z + dz
            if np.max(np.abs(dz * scale)) < tol:
                break
        else:
            raise RuntimeError("augmented static equilibrium: Newton did not converge")
        q, lam = z[:nq], z[nq:]
        q = self.project(t, q, zero)[0]
        return q, lam

    # ------------------------------------------------------------------ outputs
    def energy(self, q, qd):
        """Kinetic, gravitational potential and elastic energy at one state."""
        M, _ = self.mass_forces(q, qd)
        kin = 0.5 * qd @ M @ qd
        u = self.unpack(q)
        R = _rot(u["th1"])
        qg = self._boom_q(u["eta"])
        pot = self.g * self.cm @ (u["xi1"][1] + qg @ R[1])
        for o, th, parts in ((self.o2, u["th2"], (self.body2,)), (self.o3, u["th3"], (self.body3,)),
                             (self.o4, u["th4"], (self.body4, self.oil(q)))):
            for part in parts:
                pot += self.g * part.mass * (q[o + 1] + _rot(th)[1] @ part.centroid)
        pot += self.g * self.load_mass * u["p"][1]
        elastic = 0.5 * u["eta"] @ self.K @ u["eta"]
        return kin, pot, elastic


def _drive(model: CraneModel, mot, theta_start: float):
    """The prescribed stroke s(t) = |B0D| and the rheonomic rope length
    ℓ(t) = y_C,rigid(t) − y_L (y_C,rigid from the boom angle that s(t) gives by kinematics)."""
    geo = model.geometry
    L = geo.tip_station
    yL = model.rope_anchor_height_m
    cache = {}

    def kin(t):
        if t not in cache:
            if len(cache) > 8:
                cache.clear()
            s, sd, sdd = mot.at(t)
            th, thd, thdd = geo.boom_rates_scalar(s, sd, sdd, theta_start)
            c, sn = math.cos(th), math.sin(th)
            cache[t] = ((s, sd, sdd),
                        (geo.A0[1] + L * sn - yL, L * c * thd, L * (c * thdd - sn * thd * thd)))
        return cache[t]

    return (lambda t: kin(t)[0]), (lambda t: kin(t)[1])


def prescribed_motion(model: CraneModel, settings):
    """The prescribed stroke |B0D|(t) of the run (equation 19/20) and the start angle: shared
    input data (:func:`motion.luffing_motion`), not part of the dynamics being cross-checked."""
    if settings.ramp_s is None:
        raise ValueError("settings.ramp_s is not set")
    mot, th0, _ = luffing_motion(model.geometry, model.theta_range_rad, settings.direction,
                                 settings.profile, settings.motion_time_s, settings.ramp_s)
    return mot, th0


def build_system(model: CraneModel, settings, include_oil: bool = True,
                 baumgarte: tuple[float, float] = (20.0, 20.0)) -> tuple[AugmentedSystem, float]:
    """The augmented system of one run (its prescribed motion and hook load) and θ at t = 0."""
    mot, th0 = prescribed_motion(model, settings)
    stroke, rope = _drive(model, mot, th0)
    m_load = settings.load_kN * KN / model.gravity
    return AugmentedSystem(model, stroke, rope, m_load, include_oil, baumgarte), th0


def run_augmented(model: CraneModel, settings, t_eval=None, *, include_oil: bool = True,
                  rtol: float = 1e-8, atol: float = 1e-10,
                  baumgarte: tuple[float, float] = (20.0, 20.0), method: str = "DOP853",
                  segment_s: float = 0.25) -> dict:
    """Integrate the augmented equations for one run of ``settings`` (a
    :class:`~flexcrane_cli.dynamics.simulate.RunSettings`): static equilibrium at t = 0, then the
    motion, with Baumgarte stabilisation and coordinate projection at the end of every
    segment (the profile's breakpoints, subdivided into pieces of at most ``segment_s``).

    Only the motion and the hook load are taken from ``settings``; the integrator is this
    function's own (default: DOP853 at rtol 1e-8 — the fastest and most accurate of the
    scipy methods here, with drift ~1e-13 m; Radau at rtol 1e-7 drifts 1e-9..1.5e-8 m between the
    projections).

    Returns a dict of arrays at ``t_eval`` (default: the settings' output grid): t, theta
    (θ¹), piston_force_N, F_A0_N (nt, 2), F_B0_N (nt, 2), rope_tension_N, eta (nt, n),
    swing_rad, q, qd, lam, drift_m (nt, max length-constraint residual), drift_rad (nt),
    energy terms (kinetic, potential, elastic, constraint_work, damping_work) and
    counters.
    """
    sysm, th0 = build_system(model, settings, include_oil, baumgarte)
    mot, _ = prescribed_motion(model, settings)
    T = settings.motion_time_s
    if t_eval is None:
        t_eval = np.linspace(0.0, T, int(round(T / settings.output_step_s)) + 1)
    t_eval = np.asarray(t_eval, float)
    nq = sysm.nq
    q0, lam0 = sysm.static_equilibrium(0.0, th0)
    x = np.concatenate([q0, np.zeros(nq), [0.0, 0.0]])
    # segment ends: the breakpoints and every output time is covered
    bps = [b for b in mot.breakpoints() if b <= t_eval[-1]]
    if bps[-1] < t_eval[-1]:
        bps.append(float(t_eval[-1]))
    ends = [bps[0]]
    for a, b in zip(bps[:-1], bps[1:]):
        k = max(1, int(math.ceil((b - a) / segment_s - 1e-9)))
        ends.extend(np.linspace(a, b, k + 1)[1:])
    xs = np.full((len(t_eval), len(x)), np.nan)
    if t_eval[0] <= ends[0]:
        xs[t_eval <= ends[0]] = x
    for a, b in zip(ends[:-1], ends[1:]):
        sel = (t_eval > a) & (t_eval < b)
        at_end = np.abs(t_eval - b) <= 1e-12 * max(1.0, abs(b))
        sol = solve_ivp(sysm.rhs, (a, b), x, method=method,
                        t_eval=np.append(t_eval[sel], b), rtol=rtol, atol=atol)
        if sol.status != 0 or len(sol.t) != sel.sum() + 1:
            raise RuntimeError(f"augmented integration failed in [{a:.3f}, {b:.3f}] s: {sol.message}")
        xs[sel] = sol.y[:, :-1].T
        xe = sol.y[:, -1]
        q, qd = sysm.project(b, xe[:nq], xe[nq:2 * nq])
        x = np.concatenate([q, qd, xe[2 * nq:]])
        xs[at_end] = x  # the projected state at the segment end
    return _outputs(sysm, t_eval, xs, lam0)


def _outputs(sysm: AugmentedSystem, t_eval, xs, lam_static) -> dict:
    nq, n = sysm.nq, sysm.n
    nt = len(t_eval)
    lam = np.empty((nt, N_CONSTRAINTS))
    drift_m = np.empty(nt)
    drift_rad = np.empty(nt)
    swing = np.empty(nt)
    kin = np.empty(nt)
    pot = np.empty(nt)
    ela = np.empty(nt)
    for i, (t, x) in enumerate(zip(t_eval, xs)):
        q, qd = x[:nq], x[nq:2 * nq]
        lam[i] = sysm.solve(t, q, qd)[1]
        Phi = sysm.constraints(t, q)[0]
        drift_m[i] = np.max(np.abs(Phi[LENGTH_ROWS]))
        drift_rad[i] = np.max(np.abs(Phi[ANGLE_ROWS]))
        C = sysm.tip(q)[0]
        wv = q[sysm.o5:sysm.o5 + 2] - C
        swing[i] = math.atan2(wv[0], -wv[1])
        kin[i], pot[i], ela[i] = sysm.energy(q, qd)
    q, qd = xs[:, :nq], xs[:, nq:2 * nq]
    return dict(
        t=t_eval, theta=q[:, 2], q=q, qd=qd, lam=lam, lam_static=lam_static,
        piston_force_N=-lam[:, 11], F_A0_N=lam[:, 0:2] + lam[:, 2:4], F_B0_N=lam[:, 4:6],
        rope_tension_N=lam[:, 12], eta=q[:, 3:3 + n], swing_rad=swing,
        drift_m=drift_m, drift_rad=drift_rad,
        energy=dict(kinetic=kin, potential=pot, elastic=ela,
                    constraint_work=xs[:, 2 * nq], damping_work=xs[:, 2 * nq + 1]),
        n_rhs=sysm.n_eval, system=sysm)
