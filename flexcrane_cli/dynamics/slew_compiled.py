"""The slewing equations' right-hand side compiled with numba (the integrator's fast path).

The same equations as :meth:`~flexcrane_cli.dynamics.slew_simulate.SlewEquations.rhs_numpy`
(docs/slewing_motion.md §4), in scalar loops: for every hook load of the batch, the load's
force terms f_L, the constraint term f_c, the boom's f_b, the Sherman–Morrison solve of
(M + m_L w wᵀ/|e|²) q̈ = f_b + m_L w (eᵀf_L − ℓ f_c)/|e|² (w = N_Cᵀe), then T/m_L and ë.
The slew profile is eq. (20) in angle (cycloidal or trapezoidal ramps, at rest after the
slew), as :func:`~flexcrane_cli.dynamics.motion._scalar_unit`. The tests compare it with the
numpy form.

Profile parameters (one float64 vector): [kind (0 cycloidal, 1 trapezoidal), ψ0, ω0, t1, t2, t3].
"""
from __future__ import annotations

import math

import numpy as np
from .numba_cache import njit  # numba's njit, its cache in the user's cache directory

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def slew_rates(prof, t):
    """ψ̇, ψ̈ at t."""
    kind, w0, t1, t2, t3 = prof[0], prof[2], prof[3], prof[4], prof[5]
    if t >= t3 or t < 0.0:
        return 0.0, 0.0
    d = t3 - t2
    if kind == 0.0:
        if t <= t1:
            w = TWO_PI / t1
            return w0 * (t - math.sin(w * t) / w) / t1, w0 * (1.0 - math.cos(w * t)) / t1
        if t < t2:
            return w0, 0.0
        tau = t - t2
        w = TWO_PI / d
        return (w0 * (1.0 - (tau - math.sin(w * tau) / w) / d),
                -w0 * (1.0 - math.cos(w * tau)) / d)
    if t <= t1:
        return w0 * t / t1, w0 / t1
    if t < t2:
        return w0, 0.0
    return w0 * (1.0 - (t - t2) / d), -w0 / d


@njit(cache=True)
def slew_rhs(t, x, prof, nb, tip_r0, tip_N, G, Q, h, c, gp, K0, KGt, gs_mL, D, M_inv,
             load_mass, ell, g, alpha, damp):
    """ẋ of the batch (state per load: q (nb), e (3), q̇ (nb), ė (3), flattened)."""
    k = 2 * (nb + 3)
    B = load_mass.shape[0]
    out = np.empty_like(x)
    psid, psidd = slew_rates(prof, t)
    w2 = psid * psid
    fb = np.empty(nb)
    w = np.empty(nb)
    r = np.empty(nb)
    Mr = np.empty(nb)
    Mw = np.empty(nb)
    for b in range(B):
        o = b * k
        q = x[o:o + nb]
        e0, e1, e2 = x[o + nb], x[o + nb + 1], x[o + nb + 2]
        qd = x[o + nb + 3:o + 2 * nb + 3]
        d0, d1, d2 = x[o + 2 * nb + 3], x[o + 2 * nb + 4], x[o + 2 * nb + 5]
        # tip position and relative velocity
        rc0, rc1, rc2 = tip_r0[0], tip_r0[1], tip_r0[2]
        vc0, vc1, vc2 = 0.0, 0.0, 0.0
        for j in range(nb):
            rc0 += tip_N[0, j] * q[j]
            rc1 += tip_N[1, j] * q[j]
            rc2 += tip_N[2, j] * q[j]
            vc0 += tip_N[0, j] * qd[j]
            vc1 += tip_N[1, j] * qd[j]
            vc2 += tip_N[2, j] * qd[j]
        v0, v1 = vc0 + ell * d0, vc1 + ell * d1
        rl0, rl1 = rc0 + ell * e0, rc1 + ell * e1
        # fL = −(2ψ̇ J3 v + (ψ̈ J3 + ψ̇² J3²) r_L + g Ẑ + c ℓ ė), J3 x = (−x1, x0, 0)
        f0 = -(2.0 * psid * (-v1) + psidd * (-rl1) - w2 * rl0 + damp * ell * d0)
        f1 = -(2.0 * psid * v0 + psidd * rl0 - w2 * rl1 + damp * ell * d1)
        f2 = -(g + damp * ell * d2)
        ee = e0 * e0 + e1 * e1 + e2 * e2
        fc = (-(d0 * d0 + d1 * d1 + d2 * d2) - 2.0 * alpha * (e0 * d0 + e1 * d1 + e2 * d2)
              - 0.5 * alpha * alpha * (ee - 1.0))
        if nb > 0:
            m = load_mass[b]
            sm = m / ee
            ef = e0 * f0 + e1 * f1 + e2 * f2 - ell * fc
            for i in range(nb):
                acc = psidd * h[i] + w2 * c[i] + gp[i]
                for j in range(nb):
                    acc += ((K0[i, j] + psidd * G[i, j] + w2 * Q[i, j] - gs_mL[b] * KGt[i, j]) * q[j]
                            + (2.0 * psid * G[i, j] + D[i, j]) * qd[j])
                fb[i] = -acc
                w[i] = tip_N[0, i] * e0 + tip_N[1, i] * e1 + tip_N[2, i] * e2
                r[i] = fb[i] + sm * ef * w[i]
            wMr = 0.0
            wMw = 0.0
            for i in range(nb):
                a1 = 0.0
                a2 = 0.0
                for j in range(nb):
                    a1 += M_inv[i, j] * r[j]
                    a2 += M_inv[i, j] * w[j]
                Mr[i] = a1
                Mw[i] = a2
            for i in range(nb):
                wMr += w[i] * Mr[i]
                wMw += w[i] * Mw[i]
            fac = sm * wMr / (1.0 + sm * wMw)
            for i in range(nb):
                qdd = Mr[i] - Mw[i] * fac
                out[o + nb + 3 + i] = qdd
                f0 -= tip_N[0, i] * qdd
                f1 -= tip_N[1, i] * qdd
                f2 -= tip_N[2, i] * qdd
        T_m = (e0 * f0 + e1 * f1 + e2 * f2 - ell * fc) / ee
        for i in range(nb):
            out[o + i] = qd[i]
        out[o + nb] = d0
        out[o + nb + 1] = d1
        out[o + nb + 2] = d2
        out[o + 2 * nb + 3] = (f0 - T_m * e0) / ell
        out[o + 2 * nb + 4] = (f1 - T_m * e1) / ell
        out[o + 2 * nb + 5] = (f2 - T_m * e2) / ell
    return out
