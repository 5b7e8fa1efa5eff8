"""Radau IIA of order 5 compiled with numba: the integrator of ``solver.engine: compiled``.

The method, its step-size control and its dense output are those of Hairer & Wanner, *Solving
Ordinary Differential Equations II*, §IV.8 (RADAU5), as implemented in
``scipy.integrate.Radau``: three-stage collocation solved by simplified Newton iterations on
the transformed (one real, one complex) systems, the embedded error estimate filtered through
(γ₀/h − J)⁻¹, Gustafsson's predictive step control, a Jacobian reused until Newton converges
slowly, and the collocation polynomial as dense output. What differs is only the machinery:
the right-hand side (:mod:`compiled_rhs`), the Jacobian (forward differences), the LU
factorisations and the loop over steps are compiled, and every hook load of a batch is
integrated on its own (its own steps; a batch's results do not depend on its other loads).
The tests compare it with ``scipy.integrate.solve_ivp(method="Radau")`` (README "Speed").
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .compiled_rhs import rhs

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
OK, TOO_SMALL_STEP, NOT_FINITE = 0, 1, 2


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
def _fun(t, y, out, prm, counter):
    counter[0] += 1
    dp, W_ptr, W_col, W_val, ia, ib, ic, phi_tip, n, gravity, m_load, work = prm
    rhs(t, y, out, dp, W_ptr, W_col, W_val, ia, ib, ic, phi_tip, n, gravity, m_load, work)


@njit(cache=True)
def _jacobian(t, y, f, J, prm, counter, atol, rtol, ytmp, ftmp):
    """Forward-difference Jacobian, column step √ε (|y_j| + atol/rtol)."""
    N = len(y)
    for j in range(N):
        ytmp[:] = y
        h = math.sqrt(EPS) * (abs(y[j]) + atol / rtol)
        ytmp[j] = y[j] + h
        h = ytmp[j] - y[j]
        _fun(t, ytmp, ftmp, prm, counter)
        for i in range(N):
            J[i, j] = (ftmp[i] - f[i]) / h


@njit(cache=True)
def _initial_step(t0, y0, f0, t_bound, prm, counter, rtol, atol):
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
    _fun(t0 + h0, y1, f1, prm, counter)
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
def _segment(t0, t_bound, y, prm, rtol, atol, t_eval, y_eval, counter):
    """Integrate one smooth segment [t0, t_bound] from y (overwritten with the end state);
    states at the times ``t_eval`` (ascending, inside the segment) into ``y_eval``.
    Returns (status, time reached)."""
    N = len(y)
    C_, E_, T_, TI_, P_ = C, E, T, TI, P
    mu_r, mu_c = MU_REAL, MU_COMPLEX
    newton_tol = max(10 * EPS / rtol, min(0.03, rtol ** 0.5))
    f = np.empty(N)
    _fun(t0, y, f, prm, counter)
    h_abs = _initial_step(t0, y, f, t_bound, prm, counter, rtol, atol)
    h_abs_old = -1.0
    error_norm_old = -1.0
    J = np.empty((N, N))
    ytmp = np.empty(N)
    ftmp = np.empty(N)
    _jacobian(t0, y, f, J, prm, counter, atol, rtol, ytmp, ftmp)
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
    fr = np.empty(N)
    fc = np.empty(N, np.complex128)
    err = np.empty(N)
    ZE = np.empty(N)
    scale = np.empty(N)
    k_eval = 0
    n_eval = len(t_eval)
    while k_eval < n_eval and t_eval[k_eval] <= t:  # the start point
        y_eval[k_eval] = y
        k_eval += 1
    while t < t_bound:
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
            h_abs_old = -1.0
            error_norm_old = -1.0
        rejected = False
        accepted = False
        n_iter = 0
        rate = 0.0
        error_norm = 0.0
        safety = 0.9
        h = 0.0
        t_new = t
        while not accepted:
            if h_abs < min_step:
                return TOO_SMALL_STEP, t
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
                        _fun(t + h * C_[i], ytmp, ftmp, prm, counter)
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
                    _jacobian(t, y, f, J, prm, counter, atol, rtol, ytmp, ftmp)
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
                _fun(t, ytmp, ftmp, prm, counter)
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
            else:
                accepted = True
        recompute_jac = n_iter > 2 and rate > 1e-3
        factor = _predict_factor(h_abs, h_abs_old, error_norm, error_norm_old)
        factor = min(MAX_FACTOR, safety * factor)
        if not recompute_jac and factor < 1.2:
            factor = 1.0
        else:
            have_lu = False
        fnew = np.empty(N)
        _fun(t_new, ynew, fnew, prm, counter)
        for q in range(N):
            if not math.isfinite(ynew[q]) or not math.isfinite(fnew[q]):
                return NOT_FINITE, t_new
        if recompute_jac:
            _jacobian(t_new, ynew, fnew, J, prm, counter, atol, rtol, ytmp, ftmp)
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


@njit(cache=True)
def integrate_rows(x0, m_load, breakpoints, t_out, rtol, atol, dp, W_ptr, W_col, W_val,
                   ia, ib, ic, phi_tip, n, gravity, work_len):
    """Integrate every row of x0 (one hook load of mass ``m_load[r]`` each) over the segments
    between ``breakpoints``; states at ``t_out`` (nt, rows, N). Returns (states, right-hand-side
    evaluations per row, status per row, time reached per row)."""
    rows, N = x0.shape
    nt = len(t_out)
    xs = np.empty((nt, rows, N))
    nfev = np.zeros(rows, np.int64)
    status = np.zeros(rows, np.int64)
    t_fail = np.zeros(rows)
    work = np.empty(work_len)
    y_eval = np.empty((nt, N))
    for r in range(rows):
        prm = (dp, W_ptr, W_col, W_val, ia, ib, ic, phi_tip, n, gravity, m_load[r], work)
        counter = np.zeros(1, np.int64)
        y = x0[r].copy()
        for s in range(len(breakpoints) - 1):
            a, b = breakpoints[s], breakpoints[s + 1]
            if b <= a:
                continue
            i0 = np.searchsorted(t_out, a, side="left")
            i1 = np.searchsorted(t_out, b, side="right")
            st, t_end = _segment(a, b, y, prm, rtol, atol, t_out[i0:i1], y_eval[i0:i1], counter)
            if st != OK:
                status[r] = st
                t_fail[r] = t_end
                break
            for i in range(i0, i1):
                xs[i, r] = y_eval[i]
        nfev[r] = counter[0]
    return xs, nfev, status, t_fail
