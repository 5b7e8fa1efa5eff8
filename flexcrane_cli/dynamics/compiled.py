"""The compiled engine (``solver.engine: compiled``, docs/speed.md): the reduced equations,
the F_A resultants and the Radau IIA integrator, compiled with numba.

One module for the right-hand side and the integrator on purpose: numba caches each module's
compiled functions keyed on that file alone, so an integrator cached in another file would
keep calling a stale right-hand side after the right-hand side was edited. The F_A
resultants, which call the right-hand side, are in :mod:`.compiled_resultants`, which stamps
this file's source (a changed source compiles them afresh).

## The equations

The same equations as :meth:`dynamics.EquationsOfMotion._poly_qdd`, in scalar loops for the
compiled integrator below:

- the drive: the piston stroke profile (paper eq. 20, :mod:`motion`), the linkage inverted for
  θ, θ̇, θ̈ (eq. 19, :meth:`kinematics.LinkageGeometry.boom_rates_scalar`) and the rope length
  that keeps the load height (assumption 5, :meth:`dynamics.Drive.rope`);
- the boom's terms as the polynomial operator Y = W z(v), z_k = v[a_k] v[b_k] v[c_k],
  v = (η, η̇, 1) (:func:`~flexcrane_cli.dynamics.equations.second_order_operator`; for ``boom.theory = linear`` the
  same operator without the foreshortening tensors), stored sparse (CSR);
- the load's mass m_L B_CᵀB_C added to the boom's A₁₁(η), the block elimination of φ̈ and a
  Cholesky solve of the symmetric positive definite A₁₁.

Drive and load-case parameters: one float64 vector, :mod:`.compiled_inputs` (wind and tilt:
docs/load_cases.md; zero adds nothing).

## The integrator

The method, its step-size control and its dense output are those of Hairer & Wanner, *Solving
Ordinary Differential Equations II*, §IV.8 (RADAU5), as implemented in
``scipy.integrate.Radau``: three-stage collocation solved by simplified Newton iterations on
the transformed (one real, one complex) systems, the embedded error estimate filtered through
(γ₀/h − J)⁻¹, Gustafsson's predictive step control, a Jacobian reused until Newton converges
slowly, and the collocation polynomial as dense output. What differs is only the machinery:
the right-hand side (above), the Jacobian (forward differences), the LU
factorisations and the loop over steps are compiled, and every hook load of a batch is
integrated on its own (its own steps; a batch's results do not depend on its other loads).
The tests compare it with ``scipy.integrate.solve_ivp(method="Radau")`` (docs/speed.md).
"""
from __future__ import annotations

import math

import numpy as np
from .numba_cache import njit  # numba's njit, its cache in the user's cache directory

from .compiled_inputs import (DP_BOOM, DP_LOAD, DP_TILT, DP_WIND, PROFILE_CODE,  # noqa: F401
                              cloud_invariants, drive_parameters, geometry_parameters,
                              sparse_operator, work_size)

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def unit_profile(profile, t, t1, t2, t3):
    """Stroke increment, rate and acceleration of the unit profile (:func:`motion._scalar_unit`);
    at rest after t3 (a dwell)."""
    if t >= t3:
        t = t3
        if profile == 1:
            return t2 - t1 / 2 + (t3 - t2) / 2, 0.0, 0.0
    if t < 0.0:
        t = 0.0
    d = t3 - t2
    if profile == 0:
        if t <= t1:
            w = TWO_PI / t1
            return ((t * t / 2 + (math.cos(w * t) - 1) / (w * w)) / t1,
                    (t - math.sin(w * t) / w) / t1, (1 - math.cos(w * t)) / t1)
        if t < t2:
            return t - t1 / 2, 1.0, 0.0
        tau = t - t2
        w = TWO_PI / d
        return (t2 - t1 / 2 + tau - (tau * tau / 2 + (math.cos(w * tau) - 1) / (w * w)) / d,
                1 - (tau - math.sin(w * tau) / w) / d, -(1 - math.cos(w * tau)) / d)
    if t <= t1:
        return t * t / (2 * t1), t / t1, 1 / t1
    if t < t2:
        return t - t1 / 2, 1.0, 0.0
    tau = t - t2
    return t2 - t1 / 2 + tau - tau * tau / (2 * d), 1 - tau / d, -1 / d


@njit(cache=True)
def drive_at(t, dp):
    """θ, θ̇, θ̈, ℓ, ℓ̇, ℓ̈ at time t (:meth:`dynamics.Drive.at`)."""
    x, v, a = unit_profile(int(dp[0]), t, dp[3], dp[4], dp[5])
    v0 = dp[2]
    s, sd, sdd = dp[1] + v0 * x, v0 * v, v0 * a
    K0, P, Q = dp[6], dp[7], dp[8]
    r = math.hypot(P, Q)
    phase = math.atan2(Q, P)
    w = min(max((s * s - K0) / (2 * r), -1.0), 1.0)
    th = phase + dp[9] * math.acos(w)
    sn, cs = math.sin(th), math.cos(th)
    g1 = -P * sn + Q * cs
    g2 = -P * cs - Q * sn
    ds = g1 / s
    d2s = (g2 - ds * ds) / s
    thd = sd / ds
    thdd = (sdd - d2s * thd * thd) / ds
    L = dp[11]
    if dp[13] != 0.0:  # tilted stand: the load keeps its height along gravity
        sn, cs = math.sin(th - dp[13]), math.cos(th - dp[13])
    return (th, thd, thdd, dp[10] + L * sn - dp[12], L * cs * thd,
            L * (cs * thdd - sn * thd * thd))


@njit(cache=True)
def wind_factor(t, rise):
    """q(t)/q: the (1 − cos) gust from still air over ``rise`` s, or 1 (steady, rise 0)."""
    if rise <= 0.0 or t >= rise:
        return 1.0
    if t <= 0.0:
        return 0.0
    f = 0.5 * (1.0 - math.cos(math.pi * t / rise))
    return f * f


#: Length of a drive state (:func:`drive_state`).
N_DRIVE = 9


@njit(cache=True)
def drive_state(t, dp, ds):
    """The state-independent part of the right-hand side at time t, into ``ds``: θ, θ̇, θ̈, ℓ,
    ℓ̇, ℓ̈ (:func:`drive_at`), sin(θ − α), cos(θ − α) (gravity of a tilted stand) and the wind's
    q(t) (0 in still air). The integrator computes it once per time and reuses it for every
    state evaluated there (the Newton iterations at a stage, the Jacobian's columns)."""
    th, thd, thdd, ell, elld, elldd = drive_at(t, dp)
    ds[0] = th
    ds[1] = thd
    ds[2] = thdd
    ds[3] = ell
    ds[4] = elld
    ds[5] = elldd
    ds[6] = math.sin(th - dp[13])
    ds[7] = math.cos(th - dp[13])
    ds[8] = dp[14] * wind_factor(t, dp[15]) if dp[14] != 0.0 else 0.0


@njit(cache=True)
def rhs(t, x, out, dp, W_ptr, W_col, W_val, W_row, ia, ib, ic, phi_tip, n, gravity, m_load, work):
    """ẋ = (q̇, q̈) of one hook load, x = (η, φ, η̇, φ̇), into ``out`` (:func:`drive_state`
    and :func:`rhs_at`).

    ``work``: scratch of length ≥ nz + rows + 3 n² + 8 n + 8 (see :func:`work_size`)."""
    ds = np.empty(N_DRIVE)
    drive_state(t, dp, ds)
    rhs_at(ds, x, out, dp, W_ptr, W_col, W_val, W_row, ia, ib, ic, phi_tip, n, gravity, m_load, work)


@njit(cache=True)
def rhs_at(ds, x, out, dp, W_ptr, W_col, W_val, W_row, ia, ib, ic, phi_tip, n, gravity, m_load, work):
    """:func:`rhs` at the drive state ``ds`` of its time. The index arrays are unsigned (no
    negative-index wrap-around in the gathers); the scratch is addressed by offsets (no array
    views made per call)."""
    th, thd, thdd, ell, elld, elldd = ds[0], ds[1], ds[2], ds[3], ds[4], ds[5]
    sth, cth = ds[6], ds[7]  # θ − α: gravity of a tilted stand
    m = n + 1
    nv = 2 * n + 1
    nz = len(ia)
    nrow = 7 * n + n * n + 5  # the operator's rows (dynamics.equations._second_order_operator)
    # work layout: v, z, Y (and one slot for the padding lanes), A (n²), bx, fe, cp
    oz = nv
    oy = nv + nz
    oa = oy + nrow + 1
    ob = oa + n * n
    of = ob + n
    op = of + n
    for i in range(n):
        work[i] = x[i]
        work[n + i] = x[m + i]
    work[2 * n] = 1.0
    for k in range(nz):
        work[oz + k] = work[ia[k]] * work[ib[k]] * work[ic[k]]
    uz = np.uint64(oz)  # unsigned offset + unsigned index: no wrap-around check
    uy = np.uint64(oy)
    for g in range(len(W_ptr) - 1):  # Y = W z, LANES rows at a time (compiled_inputs.LANES)
        a0 = a1 = a2 = a3 = 0.0
        for p in range(W_ptr[g], W_ptr[g + 1]):
            a0 += W_val[p, 0] * work[uz + W_col[p, 0]]
            a1 += W_val[p, 1] * work[uz + W_col[p, 1]]
            a2 += W_val[p, 2] * work[uz + W_col[p, 2]]
            a3 += W_val[p, 3] * work[uz + W_col[p, 3]]
        work[uy + W_row[g, 0]] = a0
        work[uy + W_row[g, 1]] = a1
        work[uy + W_row[g, 2]] = a2
        work[uy + W_row[g, 3]] = a3
    thd2 = thd * thd
    c0, c1, c2, c3, c4, c5 = 1.0, thd, thdd, thd2, gravity * sth, gravity * cth
    for i in range(n):
        work[of + i] = (c0 * work[oy + i] + c1 * work[oy + n + i] + c2 * work[oy + 2 * n + i]
                        + c3 * work[oy + 3 * n + i] + c4 * work[oy + 4 * n + i]
                        + c5 * work[oy + 5 * n + i])
    nf = 6 * n
    oc = oy + nf + n * n
    qCx, qCy = work[oc + n], work[oc + n + 1]
    vCx, vCy, cC = work[oc + n + 2], work[oc + n + 3], work[oc + n + 4]
    phi, phid = x[n], x[m + n]
    sr, cr = math.sin(phi - th), math.cos(phi - th)
    ph2 = ell * phid * phid
    wx = (-2 * thd * vCy - thdd * qCy - thd2 * qCx + elldd * sr - cC
          + 2 * elld * phid * cr - ph2 * sr + gravity * sth)
    wy = (2 * thd * vCx + thdd * qCx - thd2 * qCy - elldd * cr
          + 2 * elld * phid * sr + ph2 * cr + gravity * cth)
    if dp[14] != 0.0:  # wind: drag on the load (in w) and on the boom (docs/load_cases.md)
        q = ds[8]
        fL = q * (dp[16] + dp[17] / m_load)
        wx -= fL * cth
        wy += fL * sth
        Fb = q * dp[18] * abs(sth)
        for i in range(n):
            fx = dp[19 + i]
            for j in range(n):
                fx -= dp[19 + 2 * n + i * n + j] * x[j]
            work[of + i] += Fb * (cth * fx - sth * dp[19 + n + i])
    mle = m_load * ell
    for i in range(n):
        work[ob + i] = phi_tip[0, i] - work[oc + i]
    for i in range(n):
        py_i = phi_tip[1, i]
        bx_i = work[ob + i]
        for j in range(n):
            work[oa + i * n + j] = (work[oy + nf + i * n + j]
                                    + m_load * (bx_i * work[ob + j] + py_i * phi_tip[1, j]))
        work[of + i] -= m_load * (wx * bx_i + wy * py_i)
        work[op + i] = mle * (cr * bx_i + sr * py_i)
    f_phi = -mle * (cr * wx + sr * wy)
    # Cholesky of A (in place, lower), then y1 = A⁻¹ f_eta, u = A⁻¹ coup
    for j in range(n):
        s = work[oa + j * n + j]
        for k in range(j):
            s -= work[oa + j * n + k] * work[oa + j * n + k]
        if s <= 0.0:
            s = math.nan
        d = math.sqrt(s)
        work[oa + j * n + j] = d
        for i in range(j + 1, n):
            s2 = work[oa + i * n + j]
            for k in range(j):
                s2 -= work[oa + i * n + k] * work[oa + j * n + k]
            work[oa + i * n + j] = s2 / d
    for i in range(n):  # forward
        s1, s2 = work[of + i], work[op + i]
        for k in range(i):
            s1 -= work[oa + i * n + k] * work[of + k]
            s2 -= work[oa + i * n + k] * work[ob + k]
        work[of + i] = s1 / work[oa + i * n + i]
        work[ob + i] = s2 / work[oa + i * n + i]  # bx reused for u
    for i in range(n - 1, -1, -1):  # backward
        s1, s2 = work[of + i], work[ob + i]
        for k in range(i + 1, n):
            s1 -= work[oa + k * n + i] * work[of + k]
            s2 -= work[oa + k * n + i] * work[ob + k]
        work[of + i] = s1 / work[oa + i * n + i]
        work[ob + i] = s2 / work[oa + i * n + i]
    cy = 0.0
    cu = 0.0
    for i in range(n):
        cy += work[op + i] * work[of + i]
        cu += work[op + i] * work[ob + i]
    phidd = (f_phi - cy) / (mle * ell - cu)
    for i in range(m):
        out[i] = x[m + i]
    for i in range(n):
        out[m + i] = work[of + i] - work[ob + i] * phidd
    out[m + n] = phidd


S6 = 6 ** 0.5
C = np.array([(4 - S6) / 10, (4 + S6) / 10, 1.0])
E = np.array([-13 - 7 * S6, -13 + 7 * S6, -1.0]) / 3
MU_REAL = 3 + 3 ** (2 / 3) - 3 ** (1 / 3)
MU_COMPLEX = (3 + 0.5 * (3 ** (1 / 3) - 3 ** (2 / 3))
              - 0.5j * (3 ** (5 / 6) + 3 ** (7 / 6)))
T = np.array([
    [0.09443876248897524, -0.14125529502095421, 0.03002919410514742],
    [0.25021312296533332, 0.20412935229379994, -0.38294211275726192],
    [1.0, 1.0, 0.0]])
TI = np.array([
    [4.17871859155190428, 0.32768282076106237, 0.52337644549944951],
    [-4.17871859155190428, -0.32768282076106237, 0.47662355450055044],
    [0.50287263494578682, -2.57192694985560522, 0.59603920482822492]])
P = np.array([
    [13 / 3 + 7 * S6 / 3, -23 / 3 - 22 * S6 / 3, 10 / 3 + 5 * S6],
    [13 / 3 - 7 * S6 / 3, -23 / 3 + 22 * S6 / 3, 10 / 3 - 5 * S6],
    [1 / 3, -8 / 3, 10 / 3]])
NEWTON_MAXITER = 6
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EPS = np.finfo(float).eps

#: status codes of :func:`integrate_rows`
OK, TOO_SMALL_STEP, NOT_FINITE, TOO_MANY_STEPS = 0, 1, 2, 3


@njit(cache=True)
def _lu(A, piv):
    """In-place LU with partial pivoting of a small square matrix (real or complex)."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > big:
                big = abs(A[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = tmp
        d = A[k, k]
        if d == 0:
            continue
        for i in range(k + 1, n):
            A[i, k] /= d
            f = A[i, k]
            if f != 0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]


@njit(cache=True)
def _lu_solve(LU, piv, b):
    """Solve in place with the factors of :func:`_lu`."""
    n = LU.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= LU[i, k] * b[k]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= LU[i, k] * b[k]
        b[i] = s / LU[i, i]


@njit(cache=True)
def _norm(x):
    s = 0.0
    for v in x:
        s += v * v
    return math.sqrt(s / len(x))


@njit(cache=True)
def _fun_at(ds, y, out, prm, counter):
    """The right-hand side at the drive state ``ds`` of its time (counted)."""
    counter[0] += 1
    dp, W_ptr, W_col, W_val, W_row, ia, ib, ic, phi_tip, n, gravity, m_load, work = prm
    rhs_at(ds, y, out, dp, W_ptr, W_col, W_val, W_row, ia, ib, ic, phi_tip, n, gravity, m_load, work)


@njit(cache=True)
def _fun(t, y, out, prm, counter, ds):
    """The right-hand side at time t (its drive state into the scratch ``ds``)."""
    drive_state(t, prm[0], ds)
    _fun_at(ds, y, out, prm, counter)


@njit(cache=True)
def _jacobian(t, y, f, J, prm, counter, atol, rtol, ytmp, ftmp, ds):
    """Forward-difference Jacobian, column step √ε (|y_j| + atol/rtol); the drive state at t
    once for all columns."""
    N = len(y)
    counter[1] += 1
    drive_state(t, prm[0], ds)
    for j in range(N):
        ytmp[:] = y
        h = math.sqrt(EPS) * (abs(y[j]) + atol / rtol)
        ytmp[j] = y[j] + h
        h = ytmp[j] - y[j]
        _fun_at(ds, ytmp, ftmp, prm, counter)
        for i in range(N):
            J[i, j] = (ftmp[i] - f[i]) / h


@njit(cache=True)
def _initial_step(t0, y0, f0, t_bound, prm, counter, rtol, atol, ds):
    """Hairer–Nørsett–Wanner's starting step (scipy's ``select_initial_step``, order 3)."""
    N = len(y0)
    interval = abs(t_bound - t0)
    if interval == 0.0:
        return 0.0
    scale = atol + np.abs(y0) * rtol
    d0 = _norm(y0 / scale)
    d1 = _norm(f0 / scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = y0 + h0 * f0
    f1 = np.empty(N)
    _fun(t0 + h0, y1, f1, prm, counter, ds)
    d2 = _norm((f1 - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 4.0)
    return min(100 * h0, h1, interval)


@njit(cache=True)
def _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old):
    if error_norm_old < 0 or h_abs_old < 0 or error_norm == 0:
        multiplier = 1.0
    else:
        multiplier = h_abs / h_abs_old * (error_norm_old / error_norm) ** 0.25
    if error_norm == 0:
        return np.inf
    return min(1.0, multiplier) * error_norm ** -0.25


@njit(cache=True)
def _segment(t0, t_bound, y, prm, rtol, atol, t_eval, y_eval, counter, max_steps):
    """Integrate one smooth segment [t0, t_bound] from y (overwritten with the end state);
    states at the times ``t_eval`` (ascending, inside the segment) into ``y_eval``; stops after
    ``max_steps`` steps of the row, accepted and rejected (all segments: solver.max_steps).
    Returns (status, time reached)."""
    N = len(y)
    C_, E_, T_, TI_, P_ = C, E, T, TI, P
    mu_r, mu_c = MU_REAL, MU_COMPLEX
    newton_tol = max(10 * EPS / rtol, min(0.03, rtol ** 0.5))
    f = np.empty(N)
    ds = np.empty(N_DRIVE)
    DS = np.empty((3, N_DRIVE))  # the drive at the three stages of the step being tried
    _fun(t0, y, f, prm, counter, ds)
    for q in range(N):
        if not (math.isfinite(y[q]) and math.isfinite(f[q])):
            return NOT_FINITE, t0
    h_abs = _initial_step(t0, y, f, t_bound, prm, counter, rtol, atol, ds)
    h_abs_old = error_norm_old = -1.0
    J = np.empty((N, N))
    ytmp = np.empty(N)
    ftmp = np.empty(N)
    _jacobian(t0, y, f, J, prm, counter, atol, rtol, ytmp, ftmp, ds)
    current_jac = True
    LUr = np.empty((N, N))
    LUc = np.empty((N, N), np.complex128)
    pr = np.empty(N, np.int64)
    pc = np.empty(N, np.int64)
    have_lu = False
    Z = np.zeros((3, N))
    Z0 = np.zeros((3, N))
    W = np.zeros((3, N))
    F = np.empty((3, N))
    Q = np.zeros((N, 3))
    have_sol = False
    y_old = y.copy()
    t = t0
    t_old = t0
    ynew = np.empty(N)
    fnew = np.empty(N)
    fr = np.empty(N)
    fc = np.empty(N, np.complex128)
    err = np.empty(N)
    ZE = np.empty(N)
    scale = np.empty(N)
    k_eval, n_eval = 0, len(t_eval)
    while k_eval < n_eval and t_eval[k_eval] <= t:  # the start point
        y_eval[k_eval] = y
        k_eval += 1
    while t < t_bound:
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        if not math.isfinite(h_abs):
            return NOT_FINITE, t
        if h_abs < min_step:
            h_abs = min_step
            h_abs_old = -1.0
            error_norm_old = -1.0
        rejected = accepted = False
        n_iter = 0
        rate = 0.0
        error_norm = 0.0
        safety = 0.9
        h = 0.0
        t_new = t
        while not accepted:
            if not h_abs >= min_step:  # also a NaN step
                return TOO_SMALL_STEP, t
            if counter[3] + counter[4] >= max_steps:  # accepted and rejected
                return TOO_MANY_STEPS, t
            t_new = t + h_abs
            if t_new > t_bound:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            if have_sol:  # predictor: the previous step's collocation polynomial
                for i in range(3):
                    xx = (t + h * C_[i] - t_old) / (t - t_old)
                    for q in range(N):
                        Z0[i, q] = (Q[q, 0] * xx + Q[q, 1] * xx * xx + Q[q, 2] * xx * xx * xx
                                    + y_old[q] - y[q])
            else:
                Z0[:, :] = 0.0
            for q in range(N):
                scale[q] = atol + abs(y[q]) * rtol
            for i in range(3):
                drive_state(t + h * C_[i], prm[0], DS[i])
            converged = False
            while not converged:
                if not have_lu:
                    for i in range(N):
                        for j in range(N):
                            LUr[i, j] = -J[i, j]
                            LUc[i, j] = -J[i, j]
                        LUr[i, i] += mu_r / h
                        LUc[i, i] += mu_c / h
                    _lu(LUr, pr)
                    _lu(LUc, pc)
                    counter[2] += 1
                    have_lu = True
                # simplified Newton iterations on the collocation system
                for i in range(3):
                    for q in range(N):
                        W[i, q] = TI_[i, 0] * Z0[0, q] + TI_[i, 1] * Z0[1, q] + TI_[i, 2] * Z0[2, q]
                Z[:, :] = Z0
                dW_norm_old = -1.0
                rate = -1.0
                converged = False
                n_iter = 0
                for k in range(NEWTON_MAXITER):
                    n_iter = k + 1
                    finite = True
                    for i in range(3):
                        for q in range(N):
                            ytmp[q] = y[q] + Z[i, q]
                        _fun_at(DS[i], ytmp, ftmp, prm, counter)
                        for q in range(N):
                            F[i, q] = ftmp[q]
                            if not math.isfinite(ftmp[q]):
                                finite = False
                    if not finite:
                        break
                    for q in range(N):
                        fr[q] = (TI_[0, 0] * F[0, q] + TI_[0, 1] * F[1, q] + TI_[0, 2] * F[2, q]
                                 - mu_r / h * W[0, q])
                        fc[q] = ((TI_[1, 0] + 1j * TI_[2, 0]) * F[0, q]
                                 + (TI_[1, 1] + 1j * TI_[2, 1]) * F[1, q]
                                 + (TI_[1, 2] + 1j * TI_[2, 2]) * F[2, q]
                                 - mu_c / h * (W[1, q] + 1j * W[2, q]))
                    _lu_solve(LUr, pr, fr)
                    _lu_solve(LUc, pc, fc)
                    s = 0.0
                    for q in range(N):
                        s += ((fr[q] / scale[q]) ** 2 + (fc[q].real / scale[q]) ** 2
                              + (fc[q].imag / scale[q]) ** 2)
                    dW_norm = math.sqrt(s / (3 * N))
                    if dW_norm_old >= 0:
                        rate = dW_norm / dW_norm_old
                    if rate >= 0 and (rate >= 1 or rate ** (NEWTON_MAXITER - k) / (1 - rate)
                                      * dW_norm > newton_tol):
                        break
                    for q in range(N):
                        W[0, q] += fr[q]
                        W[1, q] += fc[q].real
                        W[2, q] += fc[q].imag
                    for i in range(3):
                        for q in range(N):
                            Z[i, q] = T_[i, 0] * W[0, q] + T_[i, 1] * W[1, q] + T_[i, 2] * W[2, q]
                    if dW_norm == 0 or (rate >= 0 and rate / (1 - rate) * dW_norm < newton_tol):
                        converged = True
                        break
                    dW_norm_old = dW_norm
                if not converged:
                    if current_jac:
                        break
                    _jacobian(t, y, f, J, prm, counter, atol, rtol, ytmp, ftmp, ds)
                    current_jac = True
                    have_lu = False
            if not converged:
                h_abs *= 0.5
                have_lu = False
                continue
            for q in range(N):
                ynew[q] = y[q] + Z[2, q]
                ZE[q] = (Z[0, q] * E_[0] + Z[1, q] * E_[1] + Z[2, q] * E_[2]) / h
                err[q] = f[q] + ZE[q]
            _lu_solve(LUr, pr, err)
            for q in range(N):
                scale[q] = atol + max(abs(y[q]), abs(ynew[q])) * rtol
            s = 0.0
            for q in range(N):
                s += (err[q] / scale[q]) ** 2
            error_norm = math.sqrt(s / N)
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            if rejected and error_norm > 1:
                for q in range(N):
                    ytmp[q] = y[q] + err[q]
                _fun(t, ytmp, ftmp, prm, counter, ds)
                for q in range(N):
                    err[q] = ftmp[q] + ZE[q]
                _lu_solve(LUr, pr, err)
                s = 0.0
                for q in range(N):
                    s += (err[q] / scale[q]) ** 2
                error_norm = math.sqrt(s / N)
            if error_norm > 1 or not math.isfinite(error_norm):
                if not math.isfinite(error_norm):
                    h_abs *= MIN_FACTOR
                else:
                    factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
                    h_abs *= max(MIN_FACTOR, safety * factor)
                have_lu = False
                rejected = True
                counter[4] += 1
            else:
                accepted = True
                counter[3] += 1
        recompute_jac = n_iter > 2 and rate > 1e-3
        factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
        factor = min(MAX_FACTOR, safety * factor)
        if not recompute_jac and factor < 1.2:
            factor = 1.0
        else:
            have_lu = False
        _fun(t_new, ynew, fnew, prm, counter, ds)
        for q in range(N):
            if not math.isfinite(ynew[q]) or not math.isfinite(fnew[q]):
                return NOT_FINITE, t_new
        if recompute_jac:
            _jacobian(t_new, ynew, fnew, J, prm, counter, atol, rtol, ytmp, ftmp, ds)
            current_jac = True
        else:
            current_jac = False
        h_abs_old = h_abs
        error_norm_old = error_norm
        h_abs = h_abs * factor
        y_old[:] = y
        t_old = t
        t = t_new
        y[:] = ynew
        f[:] = fnew
        # dense output: y(t_old + x h) = y_old + Q (x, x², x³)
        for q in range(N):
            for j in range(3):
                Q[q, j] = Z[0, q] * P_[0, j] + Z[1, q] * P_[1, j] + Z[2, q] * P_[2, j]
        have_sol = True
        while k_eval < n_eval and t_eval[k_eval] <= t:
            if t_eval[k_eval] >= t:
                y_eval[k_eval] = y
            else:
                xx = (t_eval[k_eval] - t_old) / (t - t_old)
                for q in range(N):
                    y_eval[k_eval, q] = (y_old[q] + Q[q, 0] * xx + Q[q, 1] * xx * xx
                                         + Q[q, 2] * xx * xx * xx)
            k_eval += 1
    return OK, t


@njit(cache=True, nogil=True)  # threads run it in parallel (run/executor.py)
def integrate_rows(x0, m_load, breakpoints, t_out, rtol, atol, dp, W_ptr, W_col, W_val,
                   W_row, ia, ib, ic, phi_tip, n, gravity, work_len, max_steps):
    """Integrate every row of x0 (one hook load of mass ``m_load[r]`` each) over the segments
    between ``breakpoints``, at most ``max_steps`` steps per row; states at ``t_out``
    (nt, rows, N). Returns (states, statistics per row: right-hand-side evaluations, Jacobians,
    LU factorisations, accepted and rejected steps; status per row, time reached per row)."""
    rows, N = x0.shape
    nt = len(t_out)
    xs = np.empty((nt, rows, N))
    stats = np.zeros((rows, 5), np.int64)
    status = np.zeros(rows, np.int64)
    t_fail = np.zeros(rows)
    work = np.empty(work_len)
    y_eval = np.empty((nt, N))
    for r in range(rows):
        prm = (dp, W_ptr, W_col, W_val, W_row, ia, ib, ic, phi_tip, n, gravity, m_load[r], work)
        counter = stats[r]
        y = x0[r].copy()
        for s in range(len(breakpoints) - 1):
            a, b = breakpoints[s], breakpoints[s + 1]
            if b <= a:
                continue
            i0 = np.searchsorted(t_out, a, side="left")
            i1 = np.searchsorted(t_out, b, side="right")
            st, t_end = _segment(a, b, y, prm, rtol, atol, t_out[i0:i1], y_eval[i0:i1], counter,
                                 max_steps)
            if st != OK:  # the run fails with this row: the rows after it are not integrated
                status[r] = st
                t_fail[r] = t_end
                return xs, stats, status, t_fail
            for i in range(i0, i1):
                xs[i, r] = y_eval[i]
    return xs, stats, status, t_fail
