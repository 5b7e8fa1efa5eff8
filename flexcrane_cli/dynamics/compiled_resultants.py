"""The F_A resultants of the compiled engine (docs/speed.md, "The F_A resultants"): the
inertia-plus-weight resultants of every moving body at the output steps of a run, and what
its validity flags need (:mod:`.witness`), compiled with numba.

They call the right-hand side of :mod:`.compiled` (the accelerations at each step). numba
caches a module's compiled functions keyed on that module's file alone, so these would keep a
stale right-hand side after :mod:`.compiled` was edited: :data:`ENGINE_SOURCE_SHA256` is the
SHA-256 of the source of :mod:`.compiled` they were written against; when the file on disk
differs, they are compiled in every process instead of cached (correct, slow), and
``tests/test_solver_cache.py`` fails until the stamp is updated (which changes this file, so
its cache is renewed).
"""
from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from . import compiled
from .compiled import N_DRIVE, drive_state, rhs_at
from .numba_cache import njit as _njit

#: SHA-256 of dynamics/compiled.py as these functions were last compiled against it.
ENGINE_SOURCE_SHA256 = "693fe85d8a3af234600888fcde8874f89167b06084934d028497f79d9f141cfa"


def engine_source_sha256() -> str:
    """SHA-256 of the source file of :mod:`.compiled` on disk (line ends as LF)."""
    return hashlib.sha256(Path(compiled.__file__).read_bytes().replace(b"\r\n", b"\n")).hexdigest()


#: Whether the cache of this module may be used (the engine's source is the stamped one).
CACHE_OK = engine_source_sha256() == ENGINE_SOURCE_SHA256


def njit(*args, cache: bool = False, **options):
    """numba's njit, cached only when :data:`CACHE_OK`."""
    return _njit(*args, cache=cache and CACHE_OK, **options)


@njit(cache=True)
def _add_point(acc, rx, ry, ax, ay, m, gx, gy):
    """acc += (m(a + γ), r × m(a + γ)) of one mass point (crane frame; γ = (0, g) level)."""
    fx = m * (ax + gx)
    fy = m * (ay + gy)
    acc[0] += fx
    acc[1] += fy
    acc[2] += rx * fy - ry * fx


@njit(cache=True)
def _point_terms(inc, i, rx, ry, ax, ay, m, gx, gy):
    """inc[i] = what :func:`_add_point` adds for this mass point: (m(a + γ), r × m(a + γ))."""
    fx = m * (ax + gx)
    fy = m * (ay + gy)
    inc[i, 0] = fx
    inc[i, 1] = fy
    inc[i, 2] = rx * fy - ry * fx


@njit(cache=True)
def _add_force(acc, rx, ry, fx, fy):
    """acc −= (F, r × F): an external force at r (the wind)."""
    acc[0] -= fx
    acc[1] -= fy
    acc[2] -= rx * fy - ry * fx


@njit(cache=True)
def _boom_resultants(ci, x, xd, n, w, wd, c, s, A0x, A0y, gx, gy, Fb, wcx, wcy, dp, acc, P, ED):
    """acc += the boom's (Σ m(a + γ), Σ r × m(a + γ)) less its drag, from the contracted sums
    ``ci`` (:func:`~.compiled_inputs.cloud_invariants`) instead of a loop over its cloud.

    In n¹, q = (s + Φ_xη + u, Φ_yη), u = −½ηᵀGη, and a¹ = q̈ + 2θ̇ J q̇ + θ̈ J q − θ̇² q:
    Σ m a¹ = S_q̈ + 2θ̇ J S_q̇ + θ̈ J S_q − θ̇² S_q with S_• = Σ m •, and (r = A0 + R q)
    Σ m r × (a + γ) = A0 × F + Σ m q × q̈ + 2θ̇ Σ m q·q̇ + θ̈ Σ m |q|² + (R S_q) × γ,
    each sum a polynomial in (η, η̇, η̈) of degree ≤ 4 (foreshortening) with the sums of
    ``ci`` as coefficients. P, ED: scratch (n²)."""
    m = n + 1
    nn = n * n
    o1 = 5
    o2 = o1 + n
    o3 = o2 + n
    o4 = o3 + n
    o5 = o4 + n
    o6 = o5 + nn
    o7 = o6 + nn
    o8 = o7 + nn
    o9 = o8 + nn
    o10 = o9 + nn
    o11 = o10 + nn * n
    o12 = o11 + nn * n
    pxe = pxd = pxa = pye = pyd = pya = pxse = pxsd = pysa = 0.0
    for i in range(n):
        e, d, a = x[i], x[m + i], xd[m + i]
        pxe += ci[o1 + i] * e
        pxd += ci[o1 + i] * d
        pxa += ci[o1 + i] * a
        pye += ci[o2 + i] * e
        pyd += ci[o2 + i] * d
        pya += ci[o2 + i] * a
        pxse += ci[o3 + i] * e
        pxsd += ci[o3 + i] * d
        pysa += ci[o4 + i] * a
    Gee = Ged = Gea = Gdd = Gsee = Gsed = Cxxee = Cxxed = Cyyee = Cyyed = Cxyea = Cxyae = 0.0
    for i in range(n):
        ei, di, ai = x[i], x[m + i], xd[m + i]
        for j in range(n):
            ej, dj, aj = x[j], x[m + j], xd[m + j]
            k = i * n + j
            P[k] = ei * ej
            ED[k] = ei * dj
            g = ci[o5 + k]
            Gee += g * ei * ej
            Ged += g * ei * dj
            Gea += g * ei * aj
            Gdd += g * di * dj
            g = ci[o6 + k]
            Gsee += g * ei * ej
            Gsed += g * ei * dj
            g = ci[o7 + k]
            Cxxee += g * ei * ej
            Cxxed += g * ei * dj
            g = ci[o8 + k]
            Cyyee += g * ei * ej
            Cyyed += g * ei * dj
            g = ci[o9 + k]
            Cxyea += g * ei * aj
            Cxyae += g * ai * ej
    # cubic sums: T_x, T_y (symmetric in j, k) contracted with η⊗η first
    S1 = S2 = S3 = S4 = S5 = S6 = 0.0
    for i in range(n):
        ei, di, ai = x[i], x[m + i], xd[m + i]
        txp = typ = tyd = 0.0  # Σ_jk T_ijk η_jη_k, Σ_jk T_y,ijk η_jη_k, Σ_jk T_y,ijk η̇_jη̇_k
        for j in range(n):
            dj = x[m + j]
            for k in range(n):
                tx = ci[o10 + i * nn + j * n + k]
                ty = ci[o11 + i * nn + j * n + k]
                pjk = P[j * n + k]
                txp += tx * pjk
                typ += ty * pjk
                tyd += ty * (dj * x[m + k])
        S1 += ei * txp  # Σ T_x,ijk η_iη_jη_k
        S2 += di * txp  # Σ T_x,ijk η̇_iη_jη_k
        S3 += ai * typ  # Σ T_y,ijk η̈_iη_jη_k
        S6 += ei * tyd  # Σ T_y,ijk η_iη̇_jη̇_k
    for k in range(n):
        txk = tyk = 0.0  # Σ_ij T_ijk η_iη_j
        for ij in range(nn):
            txk += ci[o10 + ij * n + k] * P[ij]
            tyk += ci[o11 + ij * n + k] * P[ij]
        S4 += x[m + k] * txk  # Σ T_x,ijk η_iη_jη̇_k
        S5 += xd[m + k] * tyk  # Σ T_y,ijk η_iη_jη̈_k
    # quartic sums: Q (packed on the pairs i ≤ j, k ≤ l) against η⊗η and η⊗η̇; P, ED are
    # folded onto the pairs: Σ_kl Q_ijkl P_kl = Σ_{k≤l} Q_ij,kl P'_kl, P'_kl = P_kl + P_lk (k < l)
    npair = (n * (n + 1)) // 2
    o = 0
    for i in range(n):
        for j in range(i, n):
            if i == j:
                P[o] = x[i] * x[i]
                ED[o] = x[i] * x[m + i]
            else:
                P[o] = 2.0 * x[i] * x[j]
                ED[o] = x[i] * x[m + j] + x[j] * x[m + i]
            o += 1
    S7 = S8 = 0.0
    for a_ in range(npair):
        r1 = 0.0
        r2 = 0.0
        for b_ in range(npair):
            qv = ci[o12 + a_ * npair + b_]
            r1 += qv * P[b_]
            r2 += qv * ED[b_]
        S7 += P[a_] * r1  # Σ m (ηᵀGη)²
        S8 += P[a_] * r2  # Σ m (ηᵀGη)(ηᵀGη̇)
    Sqx = ci[1] + pxe - 0.5 * Gee
    Sqy = pye
    Svx = pxd - Ged
    Svy = pyd
    Sax = pxa - Gea - Gdd
    Say = pya
    X1 = pysa + Cxyea - 0.5 * S3 - Cxyae + S5 + S6  # Σ m q × q̈
    X2 = pxsd - Gsed + Cxxed - S4 - 0.5 * S2 + 0.5 * S8 + Cyyed  # Σ m q · q̇
    X3 = ci[2] + 2 * pxse - Gsee + Cxxee - S1 + 0.25 * S7 + Cyyee  # Σ m |q|²
    a1x = Sax - 2 * w * Svy - wd * Sqy - w * w * Sqx
    a1y = Say + 2 * w * Svx + wd * Sqx - w * w * Sqy
    M = ci[0]
    Fx = c * a1x - s * a1y + M * gx
    Fy = s * a1x + c * a1y + M * gy
    Rqx = c * Sqx - s * Sqy
    Rqy = s * Sqx + c * Sqy
    acc[0] += Fx
    acc[1] += Fy
    acc[2] += A0x * Fy - A0y * Fx + X1 + 2 * w * X2 + wd * X3 + Rqx * gy - Rqy * gx
    if Fb != 0.0:  # the drag F_b λ_g X̂ at every point: Σλ r = Σλ A0 + R Σλ q
        lqx = ci[4]
        lqy = 0.0
        for i in range(n):
            lqx += dp[19 + i] * x[i]
            lqy += dp[19 + n + i] * x[i]
            for j in range(n):
                lqx -= 0.5 * dp[19 + 2 * n + i * n + j] * x[i] * x[j]
        lam = ci[3]
        rx = lam * A0x + c * lqx - s * lqy
        ry = lam * A0y + s * lqx + c * lqy
        acc[0] -= Fb * lam * wcx
        acc[1] -= Fb * lam * wcy
        acc[2] -= Fb * (rx * wcy - ry * wcx)


@njit(cache=True, nogil=True)  # threads run it in parallel (run/executor.py)
def load_resultants(xs, t_out, m_load, dp, W_ptr, W_col, W_val, W_row, ia, ib, ic, phi_tip, n,
                    gravity, work, gp, ci, tip_y, wit):
    """Inertia-plus-weight resultants of all moving bodies at every output step and row:
    (Σ m(a + gŷ) (2), Σ r × m(a + gŷ) + Σ J α) about the world origin, (nt, rows, 3); on a
    tilted stand γ = (−g sin α, g cos α) for gŷ, less the wind's forces (docs/load_cases.md).

    Into ``wit`` (nt, rows, 4) what the validity flags of the run need (:mod:`.witness`): the
    rope tension F_rope·e and the rope force along the boom F_rope·(cos θ, sin θ), with
    F_rope = −m_L(p̈ + γ) + the load's drag (the rope's pull on the tip, as
    :func:`forces.joint_forces`), the swing φ and the tip deflection ``tip_y``·η.

    The same mass points as :func:`forces.jack_rear_from_invariants` (the boom's quadrature
    cloud with its foreshortening, its sums ``ci`` of :func:`~.compiled_inputs.cloud_invariants`;
    bracket, piston, cylinder tube, oil column, hook load);
    the moment about any point P is H_P = H_O − P × F, and d'Alembert about the tipping
    edge gives F_A (docs/model.md §6, :func:`forces.jack_rear_dalembert`)."""
    nt, rows, N = xs.shape
    m = n + 1
    out = np.empty((nt, rows, 3))
    xd = np.empty(N)
    ds = np.empty(N_DRIVE)
    acc = np.zeros(3)
    P = np.empty(n * n)
    ED = np.empty(n * n)
    nv = 2 * n + 1
    oY = nv + len(ia)
    nf = 6 * n
    oc = nf + n * n
    A0x, A0y, B0x, B0y, dx, dy = gp[0], gp[1], gp[2], gp[3], gp[4], gp[5]
    gx, gy = -gravity * math.sin(dp[13]), gravity * math.cos(dp[13])
    wcx, wcy = math.cos(dp[13]), math.sin(dp[13])  # the wind's direction X̂
    inc = np.empty((4, 3))  # per time: (F, r × F) of bracket, piston, tube, oil column
    jterm = np.empty(4)  # and their J α
    for k in range(nt):
        drive_state(t_out[k], dp, ds)  # the same for every row at this time
        th, w, wd, ell, elld, elldd = ds[0], ds[1], ds[2], ds[3], ds[4], ds[5]
        c, s = math.cos(th), math.sin(th)
        q = ds[8]
        Fb = q * dp[18] * abs(ds[6])
        # the rigid bodies move with θ alone: their terms once per time, added to every row in
        # the order of :func:`_add_point` calls (the same sums, bit for bit)
        # bracket: rigid with n¹
        bc, ang = gp[13], gp[16]
        rbx, rby = bc * math.cos(ang), bc * math.sin(ang)
        a1x = -wd * rby - w * w * rbx
        a1y = wd * rbx - w * w * rby
        _point_terms(inc, 0, A0x + c * rbx - s * rby, A0y + s * rbx + c * rby,
                     c * a1x - s * a1y, s * a1x + c * a1y, gp[14], gx, gy)
        jterm[0] = gp[15] * wd
        # cylinder line B0–D (kinematics.LinkageGeometry.linkage_rates)
        Rdx, Rdy = c * dx - s * dy, s * dx + c * dy
        rDx, rDy = A0x + Rdx - B0x, A0y + Rdy - B0y
        vDx, vDy = -w * Rdy, w * Rdx
        aDx, aDy = -wd * Rdy - w * w * Rdx, wd * Rdx - w * w * Rdy
        sl = math.hypot(rDx, rDy)
        ex, ey = rDx / sl, rDy / sl
        nx, ny = -ey, ex
        sd = ex * vDx + ey * vDy
        bd = (nx * vDx + ny * vDy) / sl
        sdd = ex * aDx + ey * aDy + sl * bd * bd
        bdd = ((nx * aDx + ny * aDy) - 2 * sd * bd) / sl
        s_head = sl - gp[6]
        m_oil = gp[17] * s_head
        J_oil = m_oil * (3 * gp[18] ** 2 + s_head * s_head) / 12.0
        for which in range(3):
            if which == 0:  # piston: moves with the stroke
                xa, xda, xdda, mass, J = s_head + gp[7], sd, sdd, gp[8], gp[9]
            elif which == 1:  # cylinder tube
                xa, xda, xdda, mass, J = gp[10], 0.0, 0.0, gp[11], gp[12]
            else:  # oil column, turning with the tube
                xa, xda, xdda, mass, J = s_head / 2, 0.0, 0.0, m_oil, J_oil
            ae = xdda - xa * bd * bd
            an = xa * bdd + 2 * xda * bd
            _point_terms(inc, 1 + which, B0x + xa * ex, B0y + xa * ey, ae * ex + an * nx,
                         ae * ey + an * ny, mass, gx, gy)
            jterm[1 + which] = J * bdd
        for r_ in range(rows):
            mL = m_load[r_]
            x = xs[k, r_]
            rhs_at(ds, x, xd, dp, W_ptr, W_col, W_val, W_row, ia, ib, ic, phi_tip, n, gravity, mL, work)
            acc[:] = 0.0
            # boom: its cloud's sums contracted once per model (:func:`_boom_resultants`)
            _boom_resultants(ci, x, xd, n, w, wd, c, s, A0x, A0y, gx, gy, Fb, wcx, wcy, dp,
                             acc, P, ED)
            for b_ in range(4):
                acc[0] += inc[b_, 0]
                acc[1] += inc[b_, 1]
                acc[2] += inc[b_, 2]
                acc[2] += jterm[b_]
            # hook load: p = C + ℓ e, accelerations of dynamics.EquationsOfMotion._poly_qdd
            qCx, qCy = work[oY + oc + n], work[oY + oc + n + 1]
            vCx, vCy, cC = work[oY + oc + n + 2], work[oY + oc + n + 3], work[oY + oc + n + 4]
            phi, phid, phidd = x[n], x[m + n], xd[m + n]
            rel = phi - th
            sr, cr = math.sin(rel), math.cos(rel)
            e1x, e1y = sr, -cr
            et1x, et1y = cr, sr
            a0x = (-2 * w * vCy - wd * qCy - w * w * qCx + elldd * e1x + 2 * elld * phid * et1x
                   - ell * phid * phid * e1x - cC)
            a0y = (2 * w * vCx + wd * qCx - w * w * qCy + elldd * e1y + 2 * elld * phid * et1y
                   - ell * phid * phid * e1y)
            for i in range(n):
                bxi = phi_tip[0, i] - work[oY + oc + i]
                a0x += bxi * xd[m + i]
                a0y += phi_tip[1, i] * xd[m + i]
            a0x += ell * phidd * et1x
            a0y += ell * phidd * et1y
            tipx, tipy = A0x + c * qCx - s * qCy, A0y + s * qCx + c * qCy
            px_, py_ = tipx + ell * math.sin(phi), tipy - ell * math.cos(phi)
            pax, pay = c * a0x - s * a0y, s * a0x + c * a0y
            _add_point(acc, px_, py_, pax, pay, mL, gx, gy)
            Frx, Fry = -mL * (pax + gx), -mL * (pay + gy)
            if q != 0.0:
                f = q * (dp[16] * mL + dp[17])
                _add_force(acc, px_, py_, f * wcx, f * wcy)
                Frx += f * wcx
                Fry += f * wcy
            wit[k, r_, 0] = Frx * math.sin(phi) - Fry * math.cos(phi)
            wit[k, r_, 1] = Frx * c + Fry * s
            wit[k, r_, 2] = phi
            d_tip = 0.0
            for i in range(n):
                d_tip += tip_y[i] * x[i]
            wit[k, r_, 3] = d_tip
            out[k, r_, 0] = acc[0]
            out[k, r_, 1] = acc[1]
            out[k, r_, 2] = acc[2]
    return out
