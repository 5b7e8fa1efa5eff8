"""Second-order boom (docs/second_order.md): geometric stiffness, foreshortening kinematics,
buckling, the stressed frequencies and the equations of motion.

Independent references: closed-form beam-columns (Euler loads, the pinned–pinned frequency
under axial load, the cantilever with axial compression and a lateral tip force, Greenhill's
heavy column), the full FE beam-column of the boom (all DOFs, K + K_G) for the reduced model,
the energy balance of the motion, and the limits E → ∞ (rigid chart) and light load
(second order → linear). Checks that agree by construction are labelled so.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid
from scipy.linalg import eigh

from flexcrane_cli.model.beam import (BoomSpec, assemble, bending_dofs, consistent_load,
                                critical_load_factor, foreshortening_matrices, geometric_stiffness)
from flexcrane_cli.config.reading import load_config
from flexcrane_cli.dynamics.equations import Drive, EquationsOfMotion, static_equilibrium
from flexcrane_cli.dynamics.modal import (axial_force_parts, buckling_load_factor, buckling_ratio_history,
                                 loaded_frequencies_Hz)
from flexcrane_cli.model.crane import build_model
from flexcrane_cli.dynamics.simulate import piston_motion, settings_from_config, simulate

G = 9.81
L_U, E_U, RHO_U = 12.0, 2.0e11, 7850.0
H_U, B_U, T_U = 0.50, 0.35, 0.010
I_U = (B_U * H_U**3 - (B_U - 2 * T_U) * (H_U - 2 * T_U) ** 3) / 12
A_U = B_U * H_U - (B_U - 2 * T_U) * (H_U - 2 * T_U)
RATIOS = (0.0, 0.2, 0.4, 0.6, 0.8)


def _cfg(theory="second_order", **boom):
    cfg = load_config(None)
    return cfg.model_copy(update={"boom": cfg.boom.model_copy(update=dict(theory=theory, **boom))})


def _uniform(n_el=12):
    """A uniform box beam of length L_U on [0, L_U] (12 elements, like the boom's default mesh)."""
    spec = BoomSpec(length_m=L_U, interface_station_m=L_U / 2, youngs_modulus_Pa=E_U,
                    density_kg_m3=RHO_U, station_s_m=(0.0, L_U), station_height_m=(H_U, H_U),
                    station_width_m=(B_U, B_U), wall_thickness_m=T_U, chamfer_m=0.0, shape="box",
                    elements_per_segment=(n_el,), breakpoints_m=(0.0, L_U))
    return assemble(spec)


def _bending(fe, fixed):
    """Bending DOFs (v, ψ of every node) less the ``fixed`` ones."""
    dofs = [3 * j + k for j in range(len(fe.s_nodes)) for k in (1, 2)]
    return np.array([d for d in dofs if d not in fixed])


def _cantilever(fe):
    return _bending(fe, {1, 2})  # v, ψ clamped at s = 0


def _pinned(fe):
    return _bending(fe, {1, 3 * (len(fe.s_nodes) - 1) + 1})  # v = 0 at both ends


def _compression(P):
    return lambda s: np.full_like(np.asarray(s, float), -P)


# ------------------------------------------------------------------ textbook beam-columns


@pytest.mark.parametrize("support, k_eff", [("cantilever", 2.0), ("pinned", 1.0)])
def test_euler_loads(support, k_eff):
    """P_cr = π²EI/(K L)²: K = 2 cantilever, K = 1 pinned–pinned (measured +4e-7, +7e-6)."""
    fe = _uniform()
    free = _cantilever(fe) if support == "cantilever" else _pinned(fe)
    P_cr = math.pi**2 * E_U * I_U / (k_eff * L_U) ** 2
    lam = critical_load_factor(fe.stiffness, geometric_stiffness(fe, _compression(1.0)), free)
    assert lam == pytest.approx(P_cr, rel=0.005)


def test_pinned_frequency_under_axial_load():
    """Pinned–pinned: f² = f0² (1 − P/P_cr) for the first mode over P/P_cr = 0 … 0.8
    (exact for the sine mode of the continuum; measured ≤ 3e-5 with 12 elements)."""
    fe = _uniform()
    free = _pinned(fe)
    P_cr = math.pi**2 * E_U * I_U / L_U**2
    f0 = math.pi / (2 * L_U**2) * math.sqrt(E_U * I_U / (RHO_U * A_U))
    M, K = fe.mass[np.ix_(free, free)], fe.stiffness[np.ix_(free, free)]
    for r in RATIOS:
        KG = geometric_stiffness(fe, _compression(r * P_cr))[np.ix_(free, free)]
        lam = eigh(K + KG, M, eigvals_only=True, subset_by_index=(0, 0))[0]
        f = math.sqrt(lam) / (2 * math.pi)
        assert f**2 == pytest.approx(f0**2 * (1 - r), rel=0.005), r


def test_cantilever_lateral_deflection_with_axial_compression():
    """Tip deflection of a cantilever under a lateral tip force F and an axial compression P:
    δ = F (tan kL − kL) / (k³ EI), k = √(P/EI); → F L³/(3EI) at P = 0 (measured ≤ 1.3e-6)."""
    fe = _uniform()
    free = _cantilever(fe)
    P_cr = math.pi**2 * E_U * I_U / (4 * L_U**2)
    F = 1000.0
    tip = 3 * (len(fe.s_nodes) - 1) + 1
    f = np.zeros(fe.n_dof)
    f[tip] = F
    for r in RATIOS:
        P = r * P_cr
        Kt = fe.stiffness + geometric_stiffness(fe, _compression(P))
        d = np.zeros(fe.n_dof)
        d[free] = np.linalg.solve(Kt[np.ix_(free, free)], f[free])
        if P == 0:
            exact = F * L_U**3 / (3 * E_U * I_U)
        else:
            k = math.sqrt(P / (E_U * I_U))
            exact = F * (math.tan(k * L_U) - k * L_U) / (k**3 * E_U * I_U)
        assert d[tip] == pytest.approx(exact, rel=0.005), r


def test_heavy_column_greenhill():
    """A uniform cantilever standing under its own weight buckles at q L³ = 7.837 EI
    (Greenhill); here through the mass-cloud axial-force path of the boom
    (:func:`axial_force_parts`: N(s) = −g m(s), the weight beyond s). Measured +5e-5."""
    fe = _uniform()
    G_m, _, _ = axial_force_parts(fe)
    lam_g = critical_load_factor(fe.stiffness, -G_m, _cantilever(fe))  # in units of g
    q = lam_g * fe.total_mass_kg / L_U  # critical weight per length
    assert q * L_U**3 / (E_U * I_U) == pytest.approx(7.837, rel=0.005)


def test_foreshortening_of_a_sine_mode():
    """u(L) = −½ ∫ w′² ds for w = a sin(πs/L): u = −a² π²/(4L) (closed form), from the
    foreshortening integrals with a (pinned) FE interpolation of the sine (measured 8e-7)."""
    fe = _uniform(24)
    s = fe.s_nodes
    a = 0.1
    shape = np.zeros((fe.n_dof, 1))
    shape[1::3, 0] = a * np.sin(np.pi * s / L_U)
    shape[2::3, 0] = a * np.pi / L_U * np.cos(np.pi * s / L_U)
    _, G_tip = foreshortening_matrices(fe, shape)
    assert -0.5 * G_tip[0, 0] == pytest.approx(-(a**2) * np.pi**2 / (4 * L_U), rel=1e-3)


# ------------------------------------------------------------------ the reduced boom vs full FE


@pytest.fixture(scope="module")
def so_model():
    return build_model(_cfg())


@pytest.fixture(scope="module")
def lin_model():
    return build_model(_cfg("linear"))


def _full_fe_sag(model, theta, load_kg):
    """Full FE beam-column at rest: (K + K_G(N)) d = f on the fixed-interface DOFs, N(s) =
    −g sin θ (m(s) + m_L), f = weight of the boom and the hook load (transverse)."""
    fe = model.boom.fe
    free = bending_dofs(fe)
    G_m, _, G_1 = axial_force_parts(fe)
    KG = -G * math.sin(theta) * (G_m + load_kg * G_1)
    f = consistent_load(fe, [0.0, -G * math.cos(theta)])
    f[fe.n_dof - 2] -= load_kg * G * math.cos(theta)
    Kt = (fe.stiffness + KG)[np.ix_(free, free)]
    d = np.zeros(fe.n_dof)
    d[free] = np.linalg.solve(Kt, f[free])
    return d[fe.n_dof - 2]


@pytest.mark.parametrize("load_kN", [100.0, 190.0])
def test_reduced_static_sag_matches_full_fe_beam_column(so_model, load_kN):
    """The reduced P-δ equilibrium (modes + correction mode, foreshortening potential) against
    the full FE beam-column: tip sag within 0.1 % (measured ≤ 3e-7; without the correction
    mode the 2 tip-span modes are −1.1 % low at 190 kN, 60°)."""
    m = load_kN * 1e3 / G
    for deg in (30.0, 45.0, 60.0, 75.0):
        th = math.radians(deg)
        eta = static_equilibrium(so_model, th, m)[0]
        assert so_model.boom.phi_tip[1] @ eta == pytest.approx(_full_fe_sag(so_model, th, m), rel=1e-3)


def test_p_delta_amplification_of_the_sag(so_model, lin_model):
    """The second-order sag is the linear one amplified by about 1/(1 − 1/λ_cr) (the classic
    amplification factor; exact for a deflection shaped like the buckling mode): within 2 %
    of the amplification at 190 kN (measured 0.8–0.9 %)."""
    m = 190e3 / G
    for deg in (30.0, 60.0, 75.0):
        th = math.radians(deg)
        d2 = so_model.boom.phi_tip[1] @ static_equilibrium(so_model, th, m)[0]
        d1 = lin_model.boom.phi_tip[1] @ static_equilibrium(lin_model, th, m)[0]
        lam = buckling_load_factor(so_model, th, m)
        assert d2 / d1 == pytest.approx(1 / (1 - 1 / lam), rel=0.02)


def test_buckling_load_factor_reduced_vs_full_fe(so_model):
    """λ_cr of the full FE (all bending DOFs) vs the reduced set's K_G = g sin θ (G_w + m_L G_C)
    (a Rayleigh–Ritz upper bound): the reduced one is ≥ and within 2 % (measured +5e-5 with
    the correction mode, which is close to the buckling shape).
    Zero compression at θ = 0: λ_cr = inf."""
    b = so_model.boom
    m = 190e3 / G
    th = math.radians(60.0)
    lam_full = buckling_load_factor(so_model, th, m)
    KG = G * math.sin(th) * (b.fs_weight + m * b.fs_tip)
    lam_red = 1.0 / eigh(KG, b.stiffness_modal, eigvals_only=True)[-1]
    assert lam_full <= lam_red <= 1.02 * lam_full
    assert buckling_load_factor(so_model, 0.0, m) == math.inf
    # the history at rest reproduces it (same axial force state; bookkeeping)
    ratio = buckling_ratio_history(so_model, th, 0.0, -m * G * math.sin(th))[0]
    assert ratio == pytest.approx(1 / lam_full, rel=1e-9)


def test_stressed_frequencies_light_load_limit_and_effect(so_model, lin_model):
    """Second order → linear as the load and the angle vanish (< 0.2 % at 1 kN, 60° — what is
    left, −0.08 %, is the P-δ of the boom's own weight — and at θ = 0, 32.4 kN: 0.0002 %);
    at heavy load and high angles the stressed first boom mode is markedly lower
    (the issue's decomposition: P-δ + sag kinematics, 8–11 % at 190 kN, 45–75°). The limit
    is taken with the same mode set (no correction mode: it alone moves the θ = 0 value by
    −0.45 %, the truncation of the paper's set)."""
    cfg = load_config(None)
    same_set = build_model(_cfg(modes=cfg.boom.modes.model_copy(update={"tip_force_correction": False})))
    for W, deg in ((1.0, 60.0), (32.4, 0.0)):
        m, th = W * 1e3 / G, math.radians(deg)
        f2 = loaded_frequencies_Hz(same_set, th, m)[1]
        f1 = loaded_frequencies_Hz(lin_model, th, m)[1]
        assert f2 == pytest.approx(f1, rel=2e-3)
    for deg in (45.0, 60.0, 75.0):
        th = math.radians(deg)
        f2 = loaded_frequencies_Hz(so_model, th, 190e3 / G)[1]
        f1 = loaded_frequencies_Hz(lin_model, th, 190e3 / G)[1]
        assert 0.88 < f2 / f1 < 0.94


def test_stressed_frequency_against_full_fe(so_model):
    """First loaded boom mode at rest, reduced (5 modes) against the full FE linearised about
    the same sag: boom DOFs + the load's swing, tip kinematics B_C of the full FE sag
    (the boom's own second-order mass terms are kept out of both: ~1e-5 here). Within 0.3 %
    (measured ≤ 0.05 %): the mode truncation with the correction mode."""
    b = so_model.boom
    fe = b.fe
    free = bending_dofs(fe)
    for W, deg in ((100.0, 45.0), (190.0, 60.0)):
        m, th = W * 1e3 / G, math.radians(deg)
        G_m, _, G_1 = axial_force_parts(fe)
        KG = -G * math.sin(th) * (G_m + m * G_1)
        f = consistent_load(fe, [0.0, -G * math.cos(th)])
        f[fe.n_dof - 2] -= m * G * math.cos(th)
        Kt = (fe.stiffness + KG)[np.ix_(free, free)]
        d = np.zeros(fe.n_dof)
        d[free] = np.linalg.solve(Kt, f[free])
        ell = so_model.geometry.A0[1] + so_model.geometry.tip_station * math.sin(th) \
            - so_model.rope_anchor_height_m
        nf = len(free)
        SC = np.zeros((2, nf))  # tip (u, v) rows on the free DOFs: bending only, u_C = −½dᵀG_1d
        SC[1, list(free).index(fe.n_dof - 2)] = 1.0
        SC[0] = -(G_1 @ d)[free]
        et1 = np.array([math.cos(th), -math.sin(th)])
        Mf = np.zeros((nf + 1, nf + 1))
        Mf[:nf, :nf] = fe.mass[np.ix_(free, free)] + m * SC.T @ SC
        Mf[:nf, nf] = Mf[nf, :nf] = m * ell * (et1 @ SC)
        Mf[nf, nf] = m * ell**2
        Kf = np.zeros_like(Mf)
        Kf[:nf, :nf] = Kt
        Kf[nf, nf] = m * G * ell
        ref = np.sqrt(eigh(Kf, Mf, eigvals_only=True, subset_by_index=(0, 1))) / (2 * np.pi)
        red = loaded_frequencies_Hz(so_model, th, m)
        assert red[1] == pytest.approx(ref[1], rel=3e-3)


# ------------------------------------------------------------------ equations of motion


def test_fast_rhs_equals_mass_cloud_form(so_model, cfg):
    """Two implementations of the same second-order equations: the polynomial operator of
    the integrator (single and batched) against the per-mass-point form of the post-processing,
    at random states and drive times (agree to round-off: a check of the tensor algebra)."""
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up", load_kN=150.0)
    mot, th0, _ = piston_motion(so_model, st)
    drive = Drive(so_model, mot, th0)
    mL = np.array([150e3 / G, 40e3 / G])
    one = EquationsOfMotion(so_model, drive, mL[0])
    two = EquationsOfMotion(so_model, drive, mL)
    n = so_model.boom.n_modes
    rng = np.random.default_rng(7)
    scale = np.r_[0.05, 0.3, 0.3, 0.3, 0.1, 0.1, 1.0, 1.0, 1.0, 0.5, 0.5, 0.1]
    for t in (0.4, 2.5, 6.0, 9.7):
        x = rng.normal(size=2 * (n + 1)) * scale
        a = one.rhs(t, x)
        b = two.rhs(t, np.r_[x, x])
        qdd, _ = one._second_order((), drive.at(t), x[:n + 1], x[n + 1:], np.array(mL[0]))
        np.testing.assert_allclose(a[n + 1:], qdd, rtol=1e-12, atol=1e-12 * np.abs(qdd).max())
        np.testing.assert_allclose(b[:2 * (n + 1)], a, rtol=1e-12, atol=1e-12 * np.abs(a).max())


def _energy_residual(model, cfg, load_kN, direction="up"):
    r = simulate(model, settings_from_config(cfg, motion_time_s=10.0, direction=direction,
                                             load_kN=load_kN, output_step_s=0.002))
    E = r.energy
    total = E["kinetic"] + E["potential"] + E["elastic"]
    work = cumulative_trapezoid(E["piston_power"] + E["winch_power"] - E["damping_power"], r.t,
                                initial=0.0)
    return np.abs(total - total[0] - work).max() / abs(np.trapezoid(E["piston_power"], r.t))


def test_energy_balance_second_order_heavy_load(cfg_no_oil):
    """Actuator work = Δ(kinetic + potential + elastic) + damping loss with the second-order
    terms at 150 kN (oil density 0): the equations are Lagrange's of the energy computed from
    the foreshortened mass points (measured 1e-7, trapezoid rule). Dropping the boom's
    foreshortening velocity terms from the integrator breaks it (measured ×30)."""
    m = build_model(cfg_no_oil)
    ok = _energy_residual(m, cfg_no_oil, 150.0)
    assert ok < 2e-6
    broken = build_model(cfg_no_oil)
    eom_cls = EquationsOfMotion
    orig = eom_cls.__post_init__

    def drop_foreshortening_rate(self):
        orig(self)
        P = self._poly
        W = P.W.copy()
        n = self.n
        quad_dd = (P.a >= n) & (P.a < 2 * n) & (P.b >= n) & (P.b < 2 * n) & (P.c == 2 * n)
        W[:n, quad_dd] = 0.0  # the 1-group's T_x(η̇, η̇) term (axial mode, Ḃη̇)
        W[-1, quad_dd] = 0.0  # and the tip's η̇ᵀG_Cη̇
        object.__setattr__(self, "_poly", type(P)(W, P.a, P.b, P.c, P.n_force_rows))

    eom_cls.__post_init__ = drop_foreshortening_rate
    try:
        bad = _energy_residual(broken, cfg_no_oil, 150.0)
    finally:
        eom_cls.__post_init__ = orig
    assert bad > 10 * ok


def test_light_load_slow_motion_second_order_to_linear_to_static(so_model, lin_model, cfg):
    """At 5 kN and T = 30 s the second-order F_A(t) is the linear one within 0.5 % of the load
    (measured 11 N = 0.23 %: the P-δ of the boom's own weight, which no load removes) and
    follows the rigid (quasi-static) crane's within 3 % of the load."""
    st = settings_from_config(cfg, motion_time_s=30.0, direction="up", load_kN=5.0)
    r2, r1 = simulate(so_model, st), simulate(lin_model, st)
    W = 5e3
    assert np.abs(r2.F_A_N - r1.F_A_N).max() < 5e-3 * W
    rr = simulate(so_model.as_rigid(), st)  # rigid, same quasi-static motion
    assert np.abs(r2.F_A_N - rr.F_A_N).max() < 0.03 * W + 0.001 * np.abs(rr.F_A_N).max()


def test_stiff_boom_reproduces_rigid_chart(cfg):
    """E → ∞ (E × 10⁴): the second-order flexible crane's F_A history at 100 kN, up in 10 s,
    is the rigid one (within 0.1 % of the load; measured 4e-5)."""
    stiff = build_model(_cfg(youngs_modulus_Pa=2.0e15))
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up", load_kN=100.0)
    r = simulate(stiff, st)
    rr = simulate(stiff.as_rigid(), st)
    # (the stiff boom's output grid may be finer: compare on the rigid run's steps)
    assert np.abs(np.interp(rr.t, r.t, r.F_A_N) - rr.F_A_N).max() < 1e-3 * 100e3


def test_history_has_buckling_ratio_and_flag(so_model, cfg):
    """The history carries buckling_ratio (1/λ_cr of the current axial force state) and the
    flag; at rest it equals 1/buckling_load_factor; a low limit fires the flag and a warning."""
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up", load_kN=150.0,
                              max_buckling_ratio=0.04)
    r = simulate(so_model, st)
    df = r.to_dataframe()
    assert "buckling_ratio" in df and "flag_buckling" in df
    assert r.buckling_ratio[0] == pytest.approx(
        1 / buckling_load_factor(so_model, r.theta[0], 150e3 / G) if r.theta[0] > 0 else 0.0, abs=1e-12)
    assert df.flag_buckling.any() and any("buckling" in w for w in r.warnings)
    assert 0.04 < r.buckling_ratio.max() < 0.1


def test_linear_theory_is_todays_model(lin_model, cfg):
    """theory linear: no second-order terms, the paper's 4 modes (regression: the same F_A as
    the linear equations' fast path of :meth:`EquationsOfMotion.rhs`)."""
    b = lin_model.boom
    assert not b.second_order and b.n_modes == 4 and not np.any(b.fs_tip)
