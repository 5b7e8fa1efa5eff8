"""Equations of motion in the independent coordinates (docs/model.md §5).

The piston speed (19) prescribes the luffing linkage completely: θ(t), θ̇, θ̈ of the boom frame
and the motion of bodies 2–4 follow from kinematics alone (:mod:`~flexcrane_cli.geometry.linkage`). What is left free
are the boom's modal coordinates η and the load swing φ. Kane's equations, projected on the
partial velocities of η̇ and φ̇, give (floating frame, n¹ components, J = 90° rotation)

  boom:  M η̈ + (2θ̇G + D) η̇ + (K − θ̇² M + θ̈ G) η = −θ̈ b + θ̇² c − g (sin θ P_x + cos θ P_y)
                                                    + Φ_Cᵀ Rᵀ F_rope
  load:  p = C + ℓ(t) e(φ),  e = (sin φ, −cos φ):  m_L ℓ e_t · (p̈ + g ŷ) = 0

with the rope force on the boom F_rope = −m_L (p̈ + g ŷ). Both are assembled into one
(n + 1)-square system A(t, x) ẍ = f(t, x, ẋ); the multipliers of the constraints are
recovered afterwards from Newton–Euler balances (:mod:`forces`).
Everything here is vectorised over leading axes (time steps, or hook loads).

``boom.theory = second_order`` (docs/second_order.md): every mass point of the boom
and the tip C also move axially by the foreshortening u_g = −½ ηᵀG_gη, so their partial
velocities are B_g = Φ_g − e_x (G_gη)ᵀ. Kane's equations with these exact kinematics,

  Σ_g m_g B_gᵀ (a_g + g ŷ¹) + K η + D η̇ = B_Cᵀ F_rope¹,   M(η) = Σ m B_gᵀB_g + m_L B_CᵀB_C,

hold the geometric stiffness of the current axial force (the work of gravity, the frame's
inertia forces and the rope force on the foreshortening: P-δ) and the sag-dependent direction
of the tip's motion; they are Lagrange's equations of the same energy, so the energy balance
stays exact. The strain energy ½ηᵀKη is unchanged (the axial mode measures the stretch).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.crane import CraneModel
from ..model.load_cases import boom_drag_vectors, gust_factor
from .motion import PistonMotion


@dataclass(frozen=True)
class Drive:
    """The prescribed rheonomic motion: boom angle and rope length as functions of time."""

    model: CraneModel
    motion: PistonMotion
    theta_start: float
    gust_rise_s: float = 0.0  # the wind's (1 − cos) rise from still air; 0: steady wind

    def wind_factor(self, t):
        """q(t)/q of the wind (docs/load_cases.md §1): the gust from still air, or 1 (steady)."""
        return gust_factor(t, self.gust_rise_s)

    def boom(self, t):
        """θ, θ̇, θ̈ of the boom frame at times t."""
        s, sd, sdd = self.motion(t)
        return self.model.geometry.boom_rates_from_stroke(s, sd, sdd, self.theta_start)

    def at(self, t: float) -> tuple[float, float, float, float, float, float]:
        """θ, θ̇, θ̈, ℓ, ℓ̇, ℓ̈ at one time, in plain floats (the integrator's fast path)."""
        th, thd, thdd = self.model.geometry.boom_rates_scalar(*self.motion.at(t), self.theta_start)
        g = self.model.geometry
        L = g.tip_station
        tilt = self.model.load_case.tilt_rad
        if tilt:  # the load keeps its height along gravity (docs/load_cases.md §2)
            c, s = math.cos(th - tilt), math.sin(th - tilt)
            return (th, thd, thdd, self.model.foot_height_m + L * s - self.model.rope_anchor_height_m,
                    L * c * thd, L * (c * thdd - s * thd * thd))
        c, s = math.cos(th), math.sin(th)
        return (th, thd, thdd, g.A0[1] + L * s - self.model.rope_anchor_height_m,
                L * c * thd, L * (c * thdd - s * thd * thd))

    def rope(self, theta, theta_dot, theta_ddot):
        """ℓ, ℓ̇, ℓ̈: rope length keeping the load height (paper assumption 5, docs/model.md §4)."""
        g = self.model.geometry
        L = g.tip_station
        tilt = self.model.load_case.tilt_rad
        if tilt:  # heights along gravity, h = y cos α − x sin α (docs/load_cases.md §2)
            thw = theta - tilt
            ell = self.model.foot_height_m + L * np.sin(thw) - self.model.rope_anchor_height_m
            return (ell, L * np.cos(thw) * theta_dot,
                    L * (np.cos(thw) * theta_ddot - np.sin(thw) * theta_dot**2))
        y_c = g.A0[1] + L * np.sin(theta)
        ell = y_c - self.model.rope_anchor_height_m
        ell_d = L * np.cos(theta) * theta_dot
        ell_dd = L * (np.cos(theta) * theta_ddot - np.sin(theta) * theta_dot**2)
        return ell, ell_d, ell_dd


try:  # the LAPACK gesv gufunc without np.linalg.solve's Python checks (5x faster for 5x5)
    from numpy.linalg import _umath_linalg

    def _solve(A, B):
        return _umath_linalg.solve(A, B, signature="dd->d")
    _solve(np.eye(2), np.ones((2, 1)))
except Exception:  # noqa: BLE001 - private numpy module; fall back to the public function
    _solve = np.linalg.solve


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
        self.second_order = bool(b.second_order)
        if self.second_order:
            ng = len(b.fe.cloud_m)
            self._so = dict(
                m=b.fe.cloud_m, s=b.fe.cloud_s, px=b.phi_cloud[:, 0, :], py=b.phi_cloud[:, 1, :],
                Gc=b.fs_cloud.reshape(ng * self.n, self.n), ng=ng,
                Myy=np.einsum("g,gi,gj->ij", b.fe.cloud_m, b.phi_cloud[:, 1], b.phi_cloud[:, 1]))
            self._poly = self.polynomial_operator()
            self._poly_single_op = None  # built on first use (scipy engine, one hook load)
            self._BC = b.phi_tip.copy()  # work array: B_C of the single-load right-hand side
            self._py_tip = np.outer(b.phi_tip[1], b.phi_tip[1])
            self._v = np.ones(2 * self.n + 1)  # work arrays of the single-load right-hand side
            self._rhs2 = np.empty((self.n, 2))
        # load cases (docs/load_cases.md): gravity tilted by α (θ − α in every gravity term);
        # the wind's drag on the load (per kg: f_L) and on the boom (per m² of side area: F_b)
        lc = self.model.load_case
        self.tilt = lc.tilt_rad
        self.wind = lc.has_wind
        if self.wind:
            self._q0 = lc.dynamic_pressure_Pa
            self._cL = (lc.load_drag_area_m2_per_kg, lc.load_drag_area_m2)
            self._cB = lc.boom_drag_coefficient
            self._lx, self._ly, self._lg = boom_drag_vectors(b, lc)

    def wind_terms(self, t, theta, load_mass):
        """Drag at time t: per kg of hook load f_L = q(t)(c·A/kg + c·A/m_L) (N/kg) and on the
        boom per m² of its side area F_b = q(t) c_B |sin(θ − α)| (N/m²); both horizontal,
        X̂¹ = (cos(θ − α), −sin(θ − α)) in n¹ (docs/load_cases.md §1). Broadcasts."""
        q = self._q0 * self.drive.wind_factor(t)
        fL = q * (self._cL[0] + self._cL[1] / np.asarray(load_mass, float))
        return fL, q * self._cB * np.abs(np.sin(np.asarray(theta) - self.tilt))

    def boom_wind_force(self, Fb, theta, eta=None):
        """Modal force of the boom's drag F_b (per m²): Σ λ_g B_gᵀ X̂¹ F_b, B_g = Φ_g − e_x (G_gη)ᵀ
        (the foreshortening part only for second order, ``eta`` given). Broadcasts (…, n)."""
        thw = np.asarray(theta) - self.tilt
        c, s = np.cos(thw)[..., None], np.sin(thw)[..., None]
        fx = self._lx if eta is None or not self.second_order else self._lx - eta @ self._lg.T
        return np.asarray(Fb)[..., None] * (c * fx - s * self._ly)

    def polynomial_operator(self):
        """The boom's terms as one operator on monomials (:func:`_second_order_operator`),
        without the hook load; for ``boom.theory = linear`` the foreshortening tensors are
        zero and it holds the linear equations (the compiled engine's input)."""
        b = self.model.boom
        key = ("polynomial_operator", float(self.tip0[0]))
        cache = b.__dict__.setdefault("_operator_cache", {})
        if key not in cache:
            cache[key] = _second_order_operator(b, self.tip0[0])
        return cache[key]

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
        if self.second_order:
            if len(shape) != 1:
                return self._second_order(shape, (th, thd, thdd, ell, elld, elldd), q, qd, mL, t)
            kin = tuple(np.broadcast_to(np.asarray(v, float), shape)
                        for v in (th, thd, thdd, ell, elld, elldd))
            return self._poly_qdd(kin, q, qd, np.asarray(mL, float), t=t)
        th, thd, thdd, ell, elld, elldd = (np.broadcast_to(v, shape)[..., None]
                                            for v in (th, thd, thdd, ell, elld, elldd))
        eta, phi = q[..., :n], q[..., n]
        etad, phid = qd[..., :n], qd[..., n:]
        # rope direction in n¹: e¹ = Rᵀ e, e = (sin φ, −cos φ); e_t = de/dφ
        rel = phi[..., None] - th
        e1 = np.concatenate([np.sin(rel), -np.cos(rel)], -1)
        et1 = np.concatenate([np.cos(rel), np.sin(rel)], -1)
        thw = th - self.tilt  # the boom's elevation above the horizontal (tilted stand)
        ghat1 = np.concatenate([np.sin(thw), np.cos(thw)], -1)  # Rᵀ Ŷ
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
        f_eta = f_eta - g * (np.sin(thw) * b.p_x + np.cos(thw) * b.p_y)
        if self.wind:  # drag on the load (through w: F_rope = −m_L w) and on the boom
            fL, Fb = self.wind_terms(np.broadcast_to(t, shape)[..., None], th, mL[..., None])
            w = w - fL * np.concatenate([np.cos(thw), -np.sin(thw)], -1)
            f_eta = f_eta + self.boom_wind_force(Fb[..., 0], thw[..., 0] + self.tilt)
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
        if self.second_order:
            if len(self.load_mass) > 1:
                return self._rhs_second_order(t, x)
            return self._rhs_second_order_single(t, x)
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
        sth, cth = math.sin(th - self.tilt), math.cos(th - self.tilt)
        pc = b.phi_tip
        qCx, qCy = self.tip0[0] + pc[0] @ eta, pc[1] @ eta
        vCx, vCy = pc[0] @ etad, pc[1] @ etad
        wx = (-2 * thd * vCy - thdd * qCy - thd * thd * qCx + elldd * sr
              + 2 * elld * phid * cr - ell * phid * phid * sr + g * sth)
        wy = (2 * thd * vCx + thdd * qCx - thd * thd * qCy - elldd * cr
              + 2 * elld * phid * sr + ell * phid * phid * cr + g * cth)
        if self.wind:
            fL, Fb = self.wind_terms(t, th, mL)
            wx, wy = wx - fL * cth, wy + fL * sth
        G, M, K, D = self._ops
        f_eta = (-(2 * thd) * (G @ etad) - D @ etad - K @ eta - thdd * (G @ eta)
                 + (thd * thd) * (M @ eta) - thdd * b.b + (thd * thd) * b.c
                 - g * (sth * b.p_x + cth * b.p_y) - mL * (wx * pc[0] + wy * pc[1]))
        if self.wind:
            f_eta = f_eta + Fb * (cth * self._lx - sth * self._ly)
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

    def _rhs_second_order_single(self, t, x):
        """:meth:`_rhs_second_order` for one hook load, in plain floats where possible."""
        self.n_eval += 1
        n = self.n
        m = n + 1
        g = self.model.gravity
        mL = float(self.load_mass[0])
        th, thd, thdd, ell, elld, elldd = self.drive.at(t)
        sth, cth = math.sin(th - self.tilt), math.cos(th - self.tilt)
        if self._poly_single_op is None:
            self._poly_single_op = _second_order_operator(self.model.boom, self.tip0[0],
                                                          float(self.load_mass[0]))
        P = self._poly_single_op
        nf = P.n_force_rows
        v = self._v
        v[:n] = x[:n]
        v[n:2 * n] = x[m:m + n]
        Y = P.W @ (v[P.a] * v[P.b] * v[P.c])
        thd2 = thd * thd
        f_eta = np.array([1.0, thd, thdd, thd2, g * sth, g * cth]) @ Y[:nf].reshape(6, n)
        o = nf + n * n
        A11 = Y[nf:o].reshape(n, n)
        hC = Y[o:o + n]
        qCx, qCy, vCx, vCy, cC = Y[o + n:o + n + 5].tolist()
        phi, phid = x[n], x[m + n]
        sr, cr = math.sin(phi - th), math.cos(phi - th)
        BC = self._BC
        BC[0] = self.model.boom.phi_tip[0] - hC
        ph2 = ell * phid * phid
        wx = (-2 * thd * vCy - thdd * qCy - thd2 * qCx + elldd * sr - cC
              + 2 * elld * phid * cr - ph2 * sr + g * sth)
        wy = (2 * thd * vCx + thdd * qCx - thd2 * qCy - elldd * cr
              + 2 * elld * phid * sr + ph2 * cr + g * cth)
        if self.wind:
            fL, Fb = self.wind_terms(t, th, mL)
            wx, wy = wx - fL * cth, wy + fL * sth
            f_eta = f_eta + Fb * (cth * (self._lx - self._lg @ x[:n]) - sth * self._ly)
        mle = mL * ell
        rhs2 = self._rhs2
        rhs2[:] = BC.T @ np.array([[-mL * wx, mle * cr], [-mL * wy, mle * sr]])
        rhs2[:, 0] += f_eta
        coup = rhs2[:, 1]
        f_phi = -mle * (cr * wx + sr * wy)
        y1, u = _solve(A11, rhs2).T
        phidd = (f_phi - coup @ y1) / (mle * ell - coup @ u)
        out = np.empty_like(x)
        out[:m] = x[m:]
        out[m:m + n] = y1 - u * phidd
        out[m + n] = phidd
        return out

    def _rhs_second_order(self, t, x):
        """:meth:`rhs` / :meth:`rhs_batch` of the second-order equations (:meth:`_poly_qdd`)."""
        self.n_eval += 1
        m = self.n + 1
        X = x.reshape(len(self.load_mass), 2 * m)
        qdd, _ = self._poly_qdd(self.drive.at(t), X[:, :m], X[:, m:], self.load_mass, parts=False,
                                t=t)
        return np.concatenate([X[:, m:], qdd], 1).ravel()

    def _poly_qdd(self, kin, q, qd, mL, parts=True, t=0.0):
        """(η̈, φ̈) and kinematics of the second-order equations for rows of coordinates q and
        speeds qd (L, n + 1), loads mL (L,), the drive ``kin`` = θ, θ̇, θ̈, ℓ, ℓ̇, ℓ̈ (floats or (L,)).
        The boom's terms are polynomials of degree ≤ 3 in (η, η̇) with drive-dependent
        coefficients: one product of the precomputed :func:`_second_order_operator` with the
        monomials of v = (η, η̇, 1) gives them all; A(η) is solved per row. Same equations as
        the mass-cloud form :meth:`_second_order` (the tests compare them)."""
        n = self.n
        b = self.model.boom
        g = self.model.gravity
        L = len(mL)
        th, thd, thdd, ell, elld, elldd = kin
        sth, cth = np.sin(th - self.tilt), np.cos(th - self.tilt)
        nf = self._poly.n_force_rows
        v = np.empty((L, 2 * n + 1))
        v[:, :n] = q[:, :n]
        v[:, n:2 * n] = qd[:, :n]
        v[:, 2 * n] = 1.0
        Y = self._poly(v)  # (L, rows)
        Yf = Y[:, :nf].reshape(L, 6, n)
        if np.ndim(th) == 0:  # one drive state for all rows (the integrator)
            f_eta = np.array([1.0, thd, thdd, thd * thd, g * sth, g * cth]) @ Yf
        else:
            coef = np.stack(np.broadcast_arrays(1.0, thd, thdd, thd * thd, g * sth, g * cth), -1)
            f_eta = (coef[..., None, :] @ Yf)[..., 0, :]
        o = nf
        A11 = Y[:, o:o + n * n].reshape(L, n, n)
        o += n * n
        hC = Y[:, o:o + n]
        qCx, qCy, vCx, vCy, cC = Y[:, o + n:o + n + 5].T
        phi, phid = q[:, n], qd[:, n]
        rel = phi - th
        sr, cr = np.sin(rel), np.cos(rel)
        pc = b.phi_tip
        bx = pc[0] - hC  # x-row of B_C, (L, n)
        ph2 = ell * phid * phid
        wx = (-2 * thd * vCy - thdd * qCy - thd * thd * qCx + elldd * sr - cC
              + 2 * elld * phid * cr - ph2 * sr + g * sth)
        wy = (2 * thd * vCx + thdd * qCx - thd * thd * qCy - elldd * cr
              + 2 * elld * phid * sr + ph2 * cr + g * cth)
        if self.wind:
            fL, Fb = self.wind_terms(t, th, mL)
            wx, wy = wx - fL * cth, wy + fL * sth
            f_eta = f_eta + self.boom_wind_force(np.broadcast_to(Fb, (L,)),
                                                 np.broadcast_to(th, (L,)), q[:, :n])
        mLc = mL[:, None]
        f_eta = f_eta - mLc * (wx[:, None] * bx + wy[:, None] * pc[1])
        A11 = A11 + mL[:, None, None] * (bx[:, :, None] * bx[:, None, :] + self._py_tip)
        coup = (mL * ell)[:, None] * (cr[:, None] * bx + sr[:, None] * pc[1])
        f_phi = -mL * ell * (cr * wx + sr * wy)
        sol = _solve(A11, np.stack([f_eta, coup], -1))
        y1, u = sol[..., 0], sol[..., 1]
        phidd = (f_phi - (coup * y1).sum(1)) / (mL * ell * ell - (coup * u).sum(1))
        qdd = np.empty((L, n + 1))
        qdd[:, :n] = y1 - u * phidd[:, None]
        qdd[:, n] = phidd
        if not parts:
            return qdd, None
        e1 = np.stack([np.sin(rel), -cr], -1)
        et1 = np.stack([cr, sr], -1)
        tip = np.stack([qCx, qCy], -1)
        vC = np.stack([vCx, vCy], -1)
        BC = np.stack([bx, np.broadcast_to(pc[1], bx.shape)], -2)
        thd1, thdd1 = np.asarray(thd)[..., None], np.asarray(thdd)[..., None]
        a0 = (2 * thd1 * _j(vC) + thdd1 * _j(tip) - thd1**2 * tip
              + np.asarray(elldd)[..., None] * e1 + (2 * elld * phid)[..., None] * et1
              - (ell * phid**2)[..., None] * e1)
        a0[:, 0] -= cC
        p_dd1 = a0 + np.einsum("lci,li->lc", BC, qdd[:, :n]) + (ell * phidd)[..., None] * et1
        out = dict(theta=np.broadcast_to(th, (L,)), theta_dot=np.broadcast_to(thd, (L,)),
                   theta_ddot=np.broadcast_to(thdd, (L,)), ell=np.broadcast_to(ell, (L,)),
                   ell_dot=np.broadcast_to(elld, (L,)), ell_ddot=np.broadcast_to(elldd, (L,)),
                   load_acc_n1=p_dd1, e1=e1, tip_n1=tip, tip_v_rel_n1=vC)
        return qdd, out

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
        sth, cth = math.sin(th - self.tilt), math.cos(th - self.tilt)
        pc = b.phi_tip
        qC = eta @ pc.T
        qCx, qCy = qC[:, 0] + self.tip0[0], qC[:, 1]
        vC = etad @ pc.T
        ph2 = ell * phid * phid
        wx = (-2 * thd * vC[:, 1] - thdd * qCy - thd * thd * qCx + elldd * sr
              + 2 * elld * phid * cr - ph2 * sr + g * sth)
        wy = (2 * thd * vC[:, 0] + thdd * qCx - thd * thd * qCy - elldd * cr
              + 2 * elld * phid * sr + ph2 * cr + g * cth)
        if self.wind:
            fL, Fb = self.wind_terms(t, th, mL)
            wx, wy = wx - fL * cth, wy + fL * sth
        G, M, K, D = self._ops
        f_eta = (eta @ (thd * thd * M - K - thdd * G).T - etad @ (2 * thd * G + D).T
                 + (thd * thd * b.c - thdd * b.b - g * (sth * b.p_x + cth * b.p_y))
                 - mL[:, None] * (wx[:, None] * pc[0] + wy[:, None] * pc[1]))
        if self.wind:
            f_eta = f_eta + Fb * (cth * self._lx - sth * self._ly)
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

    def _second_order(self, shape, kin, q, qd, mL, t=0.0):
        """(η̈, φ̈) and kinematics of the second-order equations (module docstring), for
        coordinates q, speeds qd of leading shape ``shape``; per mass point g of the boom
        r_g = q0_g + Φ_gη + e_x u_g, ṙ_g = B_gη̇, and the extra acceleration −e_x η̇ᵀG_gη̇."""
        b = self.model.boom
        n = self.n
        g = self.model.gravity
        so = self._so
        th, thd, thdd, ell, elld, elldd = (np.broadcast_to(v, shape)[..., None] for v in kin)
        eta, phi = q[..., :n], q[..., n]
        etad, phid = qd[..., :n], qd[..., n:]
        sth, cth = np.sin(th - self.tilt), np.cos(th - self.tilt)
        # boom mass cloud: foreshortening u, its rate and the quadratic-velocity term c
        h = (eta @ so["Gc"].T).reshape(shape + (so["ng"], n))  # G_g η
        hd = (etad @ so["Gc"].T).reshape(shape + (so["ng"], n))
        u = -0.5 * (h * eta[..., None, :]).sum(-1)
        ud = -(h * etad[..., None, :]).sum(-1)
        cq = (hd * etad[..., None, :]).sum(-1)
        rx = so["s"] + eta @ so["px"].T + u
        ry = eta @ so["py"].T
        vx = etad @ so["px"].T + ud
        vy = etad @ so["py"].T
        wx = -cq - 2 * thd * vy - thdd * ry - thd**2 * rx + g * sth
        wy = 2 * thd * vx + thdd * rx - thd**2 * ry + g * cth
        Bx = so["px"] - h  # (…, n_g, n)
        mB = so["m"][:, None] * Bx
        f_eta = -(np.einsum("...g,...gi->...i", wx, mB) + (so["m"] * wy) @ so["py"])
        f_eta = f_eta - eta @ b.stiffness_modal.T - etad @ b.damping_modal.T
        A11 = np.einsum("...gi,...gj->...ij", mB, Bx) + so["Myy"]
        if self.wind:  # the drag on each point of the cloud, λ_g F_b X̂¹, through B_g
            fL, Fb = self.wind_terms(np.broadcast_to(t, shape)[..., None], th, mL[..., None])
            lam = self.model.load_case.boom_width_area_m2
            f_eta = f_eta + Fb * (np.einsum("...g,...gi->...i", cth * lam, Bx)
                                  - (sth * lam) @ so["py"])
        hC = eta @ b.fs_tip  # G_C η (symmetric)
        uC = -0.5 * (hC * eta).sum(-1, keepdims=True)
        BC = np.broadcast_to(b.phi_tip, shape + (2, n)).copy()
        BC[..., 0, :] -= hC
        qC = np.concatenate([self.tip0[0] + (eta @ b.phi_tip[0])[..., None] + uC,
                             (eta @ b.phi_tip[1])[..., None]], -1)
        vC = np.einsum("...ci,...i->...c", BC, etad)
        cC = (etad @ b.fs_tip * etad).sum(-1, keepdims=True)
        rel = phi[..., None] - th
        e1 = np.concatenate([np.sin(rel), -np.cos(rel)], -1)
        et1 = np.concatenate([np.cos(rel), np.sin(rel)], -1)
        ghat1 = np.concatenate([sth, cth], -1)
        a0 = (2 * thd * _j(vC) + thdd * _j(qC) - thd**2 * qC + elldd * e1
              + 2 * elld * phid * et1 - ell * phid**2 * e1)
        a0[..., 0:1] -= cC
        w = a0 + g * ghat1
        if self.wind:
            w = w - fL * np.concatenate([cth, -sth], -1)
        m1 = mL[..., None]
        A = np.empty(shape + (n + 1, n + 1))
        A[..., :n, :n] = A11 + m1[..., None] * np.einsum("...ci,...cj->...ij", BC, BC)
        coup = np.einsum("...c,...ci->...i", et1, BC) * (ell * m1)
        A[..., :n, n] = coup
        A[..., n, :n] = coup
        A[..., n, n] = mL * ell[..., 0] ** 2
        f = np.empty(shape + (n + 1,))
        f[..., :n] = f_eta - np.einsum("...c,...ci->...i", w, BC) * m1
        f[..., n] = -mL * ell[..., 0] * (et1 * w).sum(-1)
        qdd = np.linalg.solve(A, f[..., None])[..., 0]
        p_dd1 = a0 + np.einsum("...ci,...i->...c", BC, qdd[..., :n]) + ell * qdd[..., n:] * et1
        parts = dict(theta=th[..., 0], theta_dot=thd[..., 0], theta_ddot=thdd[..., 0],
                     ell=ell[..., 0], ell_dot=elld[..., 0], ell_ddot=elldd[..., 0],
                     load_acc_n1=p_dd1, e1=e1, tip_n1=qC, tip_v_rel_n1=vC)
        return qdd, parts

    def jac_sparsity(self):
        """Block-diagonal sparsity of the batched Jacobian (loads are independent)."""
        from scipy.sparse import block_diag

        k = 2 * (self.n + 1)
        return block_diag([np.ones((k, k))] * len(self.load_mass), format="csr")


def _second_order_operator(b, tip_x0: float, tip_load_kg: float = 0.0):
    """The boom's second-order terms as one linear operator on the monomials z = v⊗v⊗v,
    v = (η, η̇, 1) (docs/second_order.md). Rows, per coefficient group
    (1, θ̇, θ̈, θ̇², g sin θ, g cos θ) of the boom's generalised force −Σ m B_gᵀ(a_g + gŷ¹) − Kη − Dη̇:

      1:    −Dη̇ − Kη + T_x(η̇,η̇) − Q(η; η̇,η̇)
      θ̇:    −2Gη̇ + 2T_y(η, η̇) − 2T_yᴶ(η, η̇)
      θ̈:    −Gη − b + ½T_y(η,η) − T_yᴶ(η,η)
      θ̇²:   Mη + c − ½T_x(η,η) + ½Q(η; η,η) − G_ws η − T_xᴶ(η,η)
      g sθ: −P_x + G_w η;    g cθ: −P_y

    then the boom's mass matrix Σ m B_gᵀB_g = M − C − Cᵀ + H(η,η) (C_ij = T_x[i,j,k]η_k),
    and the tip's G_Cη, q_Cx, q_Cy, v_Cx, v_Cy, η̇ᵀG_Cη̇, with the mass-cloud tensors
    T_x[i,j,k] = Σ m Φ_x,i G_jk, T_y[i,j,k] = Σ m Φ_y,i G_jk, Q[j,k,l,m] = Σ m G_jk G_lm
    (T^J: the same with the first index moved last); with ``tip_load_kg`` the mass rows also
    hold the load's m_L B_CᵀB_C (one hook load). Returns the :class:`SecondOrderOperator`."""
    m = b.fe.cloud_m
    px, py, G = b.phi_cloud[:, 0, :], b.phi_cloud[:, 1, :], b.fs_cloud
    n = px.shape[1]
    nv = 2 * n + 1
    Tx = np.einsum("g,gi,gjk->ijk", m, px, G)
    Ty = np.einsum("g,gi,gjk->ijk", m, py, G)
    Q = np.einsum("g,gjk,glm->jklm", m, G, G)
    # the factors of a monomial v_p v_q v_r: η (E), η̇ (D) or the constant 1 (one)
    E, D, one = slice(0, n), slice(n, 2 * n), 2 * n

    def rows(*terms, count=n):
        """Σ coef T[i, a, b, c] x_a y_b z_c as (count, nv, nv, nv) coefficients of z, each term
        (coef, T, factor blocks of x, y, z; a missing factor is the constant 1)."""
        out = np.zeros((count, nv, nv, nv))
        for coef, T, *blocks in terms:
            out[(slice(None), *blocks, *[one] * (3 - len(blocks)))] += coef * T
        return out

    TyJ = Ty.transpose(1, 2, 0)  # [j, k, i] = T_y[i, j, k]
    TxJ = Tx.transpose(1, 2, 0)
    groups = [
        rows((-1, b.damping_modal, D), (-1, b.stiffness_modal, E), (1, Tx, D, D), (-1, Q, E, D, D)),
        rows((-2, b.gyro, D), (2, Ty, E, D), (-2, TyJ, E, D)),
        rows((-1, b.gyro, E), (-1, b.b), (0.5, Ty, E, E), (-1, TyJ, E, E)),
        rows((1, b.mass_modal, E), (1, b.c), (-0.5, Tx, E, E), (0.5, Q, E, E, E),
             (-1, b.fs_weight_s, E), (-1, TxJ, E, E)),
        rows((-1, b.p_x), (1, b.fs_weight, E)),
        rows((-1, b.p_y)),
    ]
    Hm = Q.transpose(0, 2, 1, 3).reshape(n * n, n, n)  # H_ij = Q[i,k,j,l] η_k η_l
    C = Tx + Tx.transpose(1, 0, 2)  # C_ij + C_ji, linear in η
    pc, GC = b.phi_tip, b.fs_tip
    mass_terms = [(1, b.mass_modal.ravel()), (-1, C.reshape(n * n, n), E), (1, Hm, E, E)]
    if tip_load_kg:  # m_L B_CᵀB_C, B_C,x = Φ_C,x − (G_Cη)ᵀ
        cross = np.einsum("i,jk->ijk", pc[0], GC)
        mass_terms += [(tip_load_kg, (np.outer(pc[0], pc[0]) + np.outer(pc[1], pc[1])).ravel()),
                       (-tip_load_kg, (cross + cross.transpose(1, 0, 2)).reshape(n * n, n), E),
                       (tip_load_kg, np.einsum("ik,jl->ijkl", GC, GC).reshape(n * n, n, n), E, E)]
    mass = rows(*mass_terms, count=n * n)
    tip = [rows((1, GC, E)),
           rows((1, np.array([tip_x0])), (1, pc[:1], E), (-0.5, GC[None], E, E), count=1),
           rows((1, pc[1:], E), count=1), rows((1, pc[:1], D), (-1, GC[None], E, D), count=1),
           rows((1, pc[1:], D), count=1), rows((1, GC[None], D, D), count=1)]
    W = np.concatenate([x.reshape(len(x), nv ** 3) for x in groups + [mass] + tip])
    # keep the monomials that occur (W is sparse): z_k = v[a_k] v[b_k] v[c_k]
    used = np.flatnonzero(np.any(W != 0.0, axis=0))
    abc = np.array(np.unravel_index(used, (nv, nv, nv)))
    return SecondOrderOperator(W[:, used], abc[0], abc[1], abc[2], 6 * n)


@dataclass(frozen=True)
class SecondOrderOperator:
    """Y = W z(v), z_k = v[a_k] v[b_k] v[c_k]: see :func:`_second_order_operator`."""

    W: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    n_force_rows: int

    def __call__(self, v):
        return (v[..., self.a] * v[..., self.b] * v[..., self.c]) @ self.W.T


def static_equilibrium(model: CraneModel, theta, load_mass, wind_factor: float = 1.0) -> np.ndarray:
    """η of the boom at rest at angle θ under gravity and the hook load (rope vertical).

    K η = −g (sin θ P_x + cos θ P_y) − m_L g Φ_Cᵀ Rᵀ ŷ.

    Second order: the potential of gravity on the foreshortened points adds
    −g sin θ (G_w + m_L G_C) η (docs/second_order.md); the equilibrium stays linear in η
    for the quadratic foreshortening, (K − g sin θ (G_w + m_L G_C)) η = f: the P-δ-amplified sag.

    Load cases (docs/load_cases.md): θ − α in place of θ on a tilted stand; with wind (at
    ``wind_factor`` × its full pressure: 0 for the still air before a gust) the rope also pulls
    the tip with the load's drag F_w X̂¹ and the boom carries its own drag F_b λ_g X̂¹; second
    order adds their foreshortening terms cos(θ − α) (F_w G_C + F_b Σ λ_g G_g) to K_t.

    ``theta`` and ``load_mass`` broadcast against each other (a scalar or one value per case):
    η is (cases, n), one batched solve.
    """
    b = model.boom
    mL, th = np.broadcast_arrays(np.atleast_1d(np.asarray(load_mass, float)),
                                 np.atleast_1d(np.asarray(theta, float)))
    if b.n_modes == 0:
        return np.zeros((len(mL), 0))
    g = model.gravity
    lc = model.load_case
    thw = th - lc.tilt_rad
    ghat1 = np.stack([np.sin(thw), np.cos(thw)], axis=-1)  # (cases, 2)
    f = -g * (ghat1 @ np.stack([b.p_x, b.p_y])) - (mL[:, None] * g) * (ghat1 @ b.phi_tip)
    wind = lc.has_wind and wind_factor > 0
    if wind:
        F_w = lc.load_wind_N(mL, wind_factor)
        Fb = lc.boom_wind_N(th, wind_factor)
        lx, ly, lg = boom_drag_vectors(b, lc)
        xhat1 = np.stack([np.cos(thw), -np.sin(thw)], axis=-1)
        f = (f + F_w[:, None] * (xhat1 @ b.phi_tip)
             + Fb[:, None] * (xhat1[:, :1] * lx + xhat1[:, 1:] * ly))
    if not b.second_order:  # K for every case: one factorisation, the cases as right-hand sides
        return np.linalg.solve(b.stiffness_modal, f.T).T
    Kt = b.stiffness_modal - (g * np.sin(thw))[:, None, None] * (
        b.fs_weight + mL[:, None, None] * b.fs_tip)
    if wind:
        Kt = Kt + np.cos(thw)[:, None, None] * (F_w[:, None, None] * b.fs_tip
                                                + Fb[:, None, None] * lg)
    return np.linalg.solve(Kt, f[..., None])[..., 0]


def static_swing_rad(model: CraneModel, load_mass, wind_factor: float = 1.0) -> np.ndarray:
    """The hook load's swing angle φ at rest (from the crane frame's −y toward +x): the rope
    along the load's weight and drag, m_L g⃗ + F_w X̂ (docs/load_cases.md); 0 on a level stand
    in still air, α on a tilted one."""
    lc = model.load_case
    mL = np.atleast_1d(np.asarray(load_mass, float))
    a, g = lc.tilt_rad, model.gravity
    fx = np.full(len(mL), g * math.sin(a))
    fy = np.full(len(mL), -g * math.cos(a))
    if lc.has_wind and wind_factor > 0:
        fw = lc.load_wind_N(mL, wind_factor) / mL
        fx, fy = fx + fw * math.cos(a), fy + fw * math.sin(a)
    if a == 0.0 and not (lc.has_wind and wind_factor > 0):
        return np.zeros(len(mL))
    return np.arctan2(fx, -fy)
