"""The largest eigenvalue of many small symmetric matrices, compiled (the buckling ratio of
every output step, :func:`~flexcrane_cli.dynamics.modal.buckling_ratio_history`; docs/speed.md,
"Issue 22, round 2: in process").

Householder reduction to a tridiagonal T (Golub & Van Loan §8.3.1), then T's largest eigenvalue:
bisection on Sturm counts (the LDLᵀ pivots of T − xI, guarded by pivmin as LAPACK's dstebz)
until it alone is in the bracket, then Newton on det(T − xI) from above the largest root, where
Newton converges monotonically. Exact to round-off, not a Ritz bound. Floating-point errors give inf or NaN, never an
exception (error_model="numpy"); the caller replaces a non-finite result by numpy's eigvalsh.
"""
from __future__ import annotations

import math

import numpy as np

from .numba_cache import njit  # numba's njit, its cache in the user's cache directory


@njit(cache=True, error_model="numpy")
def _tridiagonal(W, d, e):
    """Householder: W (k×k, overwritten) → diagonal d, subdiagonal e (e[k-1] = 0)."""
    k = W.shape[0]
    v = np.empty(k)
    p = np.empty(k)
    for j in range(k - 2):
        m0 = j + 1
        s = 0.0
        for i in range(m0, k):
            s += W[i, j] * W[i, j]
        d[j] = W[j, j]
        if s == 0.0:
            e[j] = 0.0
            continue
        alpha = -math.sqrt(s) if W[m0, j] >= 0.0 else math.sqrt(s)
        e[j] = alpha
        for i in range(m0, k):
            v[i] = W[i, j]
        v[m0] -= alpha
        beta = 2.0 / (s - 2.0 * alpha * W[m0, j] + alpha * alpha)  # 2 / |v|²
        for i in range(m0, k):
            acc = 0.0
            for l in range(m0, k):
                acc += W[i, l] * v[l]
            p[i] = beta * acc
        K = 0.0
        for i in range(m0, k):
            K += v[i] * p[i]
        K *= 0.5 * beta
        for i in range(m0, k):
            p[i] -= K * v[i]
        for i in range(m0, k):
            for l in range(m0, k):
                W[i, l] -= v[i] * p[l] + p[i] * v[l]
    if k >= 2:
        d[k - 2] = W[k - 2, k - 2]
        e[k - 2] = W[k - 1, k - 2]
    d[k - 1] = W[k - 1, k - 1]
    e[k - 1] = 0.0


@njit(cache=True, error_model="numpy")
def _count_below(d, e2, x, pivmin):
    """Sturm count: the number of eigenvalues of the tridiagonal (d, e²) below x."""
    cnt = 0
    q = d[0] - x
    if abs(q) < pivmin:
        q = -pivmin
    if q < 0.0:
        cnt += 1
    for i in range(1, d.shape[0]):
        q = d[i] - x - e2[i - 1] / q
        if abs(q) < pivmin:
            q = -pivmin
        if q < 0.0:
            cnt += 1
    return cnt


@njit(cache=True, error_model="numpy")
def _largest_tridiagonal(d, e):
    """Largest eigenvalue of the symmetric tridiagonal (d, e): bisection on Sturm counts until
    it alone is in [lo, hi], then Newton on det(T − xI) from hi (monotone from above the
    largest root), ending where the step no longer shrinks x."""
    k = d.shape[0]
    eps = 2.220446049250313e-16
    e2 = np.empty(k)
    lo, hi, tnorm = 1e308, -1e308, 0.0
    for i in range(k):
        e2[i] = e[i] * e[i]
        r = abs(e[i]) + (abs(e[i - 1]) if i > 0 else 0.0)
        lo = min(lo, d[i] - r)
        hi = max(hi, d[i] + r)
        tnorm = max(tnorm, abs(d[i]) + r)
    if tnorm == 0.0:
        return 0.0
    pivmin = 2.2250738585072014e-308 * max(1.0, tnorm * tnorm)
    hi += 2 * eps * tnorm  # strictly above
    lo -= 2 * eps * tnorm
    for _ in range(200):  # isolate the largest eigenvalue
        if _count_below(d, e2, lo, pivmin) >= k - 1:
            break
        mid = 0.5 * (lo + hi)
        if _count_below(d, e2, mid, pivmin) == k:
            hi = mid
        else:
            lo = mid
        if hi - lo <= 4 * eps * tnorm:
            return 0.5 * (lo + hi)
    x = hi
    for _ in range(100):  # Newton from above: x_{j+1} = x_j − p/p′, p′/p = Σ q_i′/q_i
        q = d[0] - x
        if abs(q) < pivmin:
            q = -pivmin
        dq = -1.0
        s = dq / q
        for i in range(1, k):
            qn = d[i] - x - e2[i - 1] / q
            dq = -1.0 + e2[i - 1] * ((dq / q) / q)
            q = qn
            if abs(q) < pivmin:
                q = -pivmin
            s += dq / q
        if s == 0.0:
            break
        step = 1.0 / s  # p/p′
        xn = x - step
        if not (xn < x) or xn < lo:
            break
        x = xn
        if x - lo <= 0.0 or abs(step) <= 2 * eps * abs(x):
            break
    return x


@njit(cache=True, error_model="numpy")
def largest_eigenvalues(A):
    """The largest eigenvalue of each symmetric matrix A[t] (nt, k, k): Householder
    tridiagonalisation, then :func:`_largest_tridiagonal` (the same backward-stable class as
    LAPACK's dsyevd, about 2.5x faster for the small blocks of the buckling ratio)."""
    nt, k, _ = A.shape
    out = np.empty(nt)
    W = np.empty((k, k))
    d = np.empty(k)
    e = np.empty(k)
    for t in range(nt):
        W[:, :] = A[t]
        _tridiagonal(W, d, e)
        out[t] = _largest_tridiagonal(d, e)
    return out
