"""Cross-check of the production solver (reduced: θ(t) prescribed in closed form, η and φ
integrated, constraint forces recovered by Newton–Euler balances) against the independent
augmented constrained-multiplier form of the paper (eq. 4–19, :mod:`tests.references.augmented`).

Tolerances: both integrations run at rtol ≤ 1e-8; the measured difference shrinks with the
integrator tolerance (production rtol 1e-5 / 1e-7 / 1e-9 against the augmented run:
≈ 1e-6 / 1e-8 / 2e-10 of the peak values), i.e. it is integration error only. The
assertions use 1e-6 of each quantity's peak, two to three orders above what is measured.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.references.augmented import (ANGLE_ROWS, LENGTH_ROWS, N_CONSTRAINTS, build_system,
                                     prescribed_motion, run_augmented)
from flexcrane_cli.charts.sectors import slew_axis_loads
from flexcrane_cli.dynamics.simulate import (piston_motion, settings_from_config, simulate,
                                             simulate_batch)

LOAD_KN = 32.4
T = 10.0
REL_TOL = 1e-6  # of the peak of each quantity (measured: ~1e-9 .. 2e-10)
DRIFT_TOL_M = 1e-8
PROD_TOL = dict(rtol=1e-9, atol=1e-11)

QUANTITIES = ("piston_force_N", "F_A0_N", "F_B0_N", "eta", "swing_rad")


def _system(model, settings, include_oil=True):
    return build_system(model, settings, include_oil)[0]


def _rel_diff(prod, aug):
    """max |prod − aug| over time, per component, relative to the peak |prod|."""
    prod, aug = np.asarray(prod), np.asarray(aug)
    assert prod.shape == aug.shape
    return np.max(np.abs(prod - aug), axis=0) / np.max(np.abs(prod), axis=0)


def _augmented_F_A(aug):
    """F_A of eq. (21) from the augmented joint forces on the chassis (the multipliers)."""
    model = aug["system"].model
    geo = model.geometry
    FA0, FB0 = aug["F_A0_N"], aug["F_B0_N"]
    return (-FA0[:, 0] * geo.arm_A1_m - FA0[:, 1] * geo.arm_A2_m - FB0[:, 0] * geo.arm_B1_m
            - FB0[:, 1] * geo.arm_B2_m + model.chassis_weight_N * geo.arm_chassis_m) / geo.arm_jacks_m


def _augmented_moment(aug, P):
    """Moment about P of the joint forces on the chassis at A0 and B0, Σ (r − P) × F: the
    quantity of :func:`simulate.chassis_moment_history` from the multipliers."""
    geo = aug["system"].model.geometry

    def cross(r, F):
        return (r[0] - P[0]) * F[:, 1] - (r[1] - P[1]) * F[:, 0]

    return cross(geo.A0, aug["F_A0_N"]) + cross(geo.B0, aug["F_B0_N"])


def _compare(prod, aug):
    out = {}
    for k in QUANTITIES:
        p = getattr(prod, k)
        if p.size == 0:
            continue
        out[k] = np.atleast_1d(_rel_diff(p, aug[k]))
    return out


@pytest.fixture(scope="module")
def flexible_up(cfg, model):
    st = settings_from_config(cfg, motion_time_s=T, load_kN=LOAD_KN, direction="up", **PROD_TOL)
    prod = simulate(model, st)
    aug = run_augmented(model, st, prod.t)
    return st, prod, aug


@pytest.fixture(scope="module")
def rigid_runs(cfg, model):
    rigid = model.as_rigid()
    runs = {}
    for direction in ("up", "down"):
        st = settings_from_config(cfg, motion_time_s=T, load_kN=LOAD_KN, direction=direction,
                                  **PROD_TOL)
        prod = simulate(rigid, st)
        runs[direction] = (st, prod, run_augmented(rigid, st, prod.t))
    return runs


# --------------------------------------------------------------------- the formulation itself
def test_prescribed_motion_is_the_production_one(cfg, model):
    for direction in ("up", "down"):
        st = settings_from_config(cfg, motion_time_s=T, load_kN=LOAD_KN, direction=direction)
        mine, th0 = prescribed_motion(model, st)
        prod, pth0, _ = piston_motion(model, st)
        t = np.linspace(0, T, 101)
        assert th0 == pth0
        np.testing.assert_allclose(np.array(mine(t)), np.array(prod(t)), rtol=0, atol=1e-12)


def test_mass_integrals_equal_cloud_summation(cfg):
    """(The invariant form is that of the linear boom; the second-order one sums the cloud.)"""
    from flexcrane_cli.model.crane import build_model

    model = build_model(cfg.model_copy(update={"boom": cfg.boom.model_copy(update={"theory": "linear"})}))
    st = settings_from_config(cfg, motion_time_s=T, load_kN=LOAD_KN)
    sysm = _system(model, st)
    rng = np.random.default_rng(1)
    for _ in range(3):
        q = sysm.rigid_guess(0.0, rng.uniform(0, 1.3)) + 0.01 * rng.standard_normal(sysm.nq)
        qd = rng.standard_normal(sysm.nq)
        M1, f1 = sysm.mass_forces(q, qd)
        M2, f2 = sysm.mass_forces_cloud(q, qd)
        np.testing.assert_allclose(M1, M2, rtol=0, atol=1e-12 * np.abs(M2).max())
        np.testing.assert_allclose(f1, f2, rtol=0, atol=1e-12 * np.abs(f2).max())
        assert np.allclose(M1, M1.T)
        assert np.linalg.eigvalsh(M1).min() > 0


def test_constraint_jacobian_and_gamma_by_finite_differences(cfg, model):
    st = settings_from_config(cfg, motion_time_s=T, load_kN=LOAD_KN)
    sysm = _system(model, st)
    rng = np.random.default_rng(2)
    t = 1.7
    q = sysm.rigid_guess(t, 0.4) + 0.01 * rng.standard_normal(sysm.nq)
    qd = rng.standard_normal(sysm.nq)
    qdd = rng.standard_normal(sysm.nq)
    Phi, Cq, Ct, gam = sysm.constraints(t, q, qd)
    h = 1e-6
    J = np.empty_like(Cq)
    for j in range(sysm.nq):
        dq = np.zeros(sysm.nq)
        dq[j] = h
        J[:, j] = (sysm.constraints(t, q + dq)[0] - sysm.constraints(t, q - dq)[0]) / (2 * h)
    np.testing.assert_allclose(Cq, J, rtol=0, atol=1e-7)

    # along q(τ) = q + qd τ + qdd τ²/2:  d²Φ/dτ² = Φ_q qdd − γ at τ = 0
    def phi_at(tau):
        return sysm.constraints(t + tau, q + qd * tau + 0.5 * qdd * tau**2)[0]

    h = 1e-4
    d2 = (phi_at(h) - 2 * phi_at(0.0) + phi_at(-h)) / h**2
    d1 = (phi_at(h) - phi_at(-h)) / (2 * h)
    np.testing.assert_allclose(d1, Cq @ qd + Ct, rtol=0, atol=1e-6)
    np.testing.assert_allclose(d2, Cq @ qdd - gam, rtol=0, atol=2e-4)


def test_dropped_sliding_equation_is_dependent(cfg, model):
    """Equation (13), the transverse sliding joint at A, is a combination of the pivots at A0
    and the rotation equation (14): adding it does not raise the rank."""
    st = settings_from_config(cfg, motion_time_s=T, load_kN=LOAD_KN)
    sysm = _system(model, st)
    q, _ = sysm.static_equilibrium(0.0, model.theta_range_rad[0])
    Cq = sysm.constraints(0.0, q)[1]
    val, row = sysm.constraint_A_transverse(q)
    assert np.linalg.matrix_rank(Cq) == N_CONSTRAINTS
    assert np.linalg.matrix_rank(np.vstack([Cq, row])) == N_CONSTRAINTS
    assert abs(val) < 1e-12
    assert sysm.nq - N_CONSTRAINTS == model.boom.n_modes + 1  # η and the load swing


def test_static_equilibrium_matches_production_start(cfg, model, flexible_up):
    st, prod, aug = flexible_up
    sysm = aug["system"]
    q = aug["q"][0]
    # at rest: zero accelerations, the multipliers are the static joint forces
    qdd, lam, _ = sysm.solve(0.0, q, np.zeros(sysm.nq))
    assert np.abs(qdd).max() < 1e-6
    np.testing.assert_allclose(lam, aug["lam_static"], rtol=0, atol=1e-6 * np.abs(lam).max())
    np.testing.assert_allclose(aug["eta"][0], prod.eta[0], rtol=0, atol=1e-9)
    assert abs(aug["piston_force_N"][0] - prod.piston_force_N[0]) < 1e-8 * prod.piston_force_N[0]
    assert abs(aug["swing_rad"][0]) < 1e-12
    assert abs(aug["rope_tension_N"][0] - LOAD_KN * 1000) < 1e-6


def test_energy_balance_without_oil(cfg, model):
    """Independent check of the augmented side: actuator + winch work (the power of the
    rheonomic constraint forces) = change of kinetic + potential + elastic energy + damping
    loss. Exact for constant masses (the oil column, a variable mass, is left out here)."""
    st = settings_from_config(cfg, motion_time_s=T, load_kN=LOAD_KN)
    aug = run_augmented(model, st, np.linspace(0.0, 2.5, 251), include_oil=False)
    e = aug["energy"]
    E = e["kinetic"] + e["potential"] + e["elastic"]
    residual = E - E[0] - e["constraint_work"] + e["damping_work"]
    assert np.abs(e["constraint_work"]).max() > 1e4
    assert e["damping_work"][-1] > 0
    assert np.abs(residual).max() < 1e-9 * np.abs(e["constraint_work"]).max() + 1e-6
    assert aug["drift_m"].max() < DRIFT_TOL_M


# --------------------------------------------------------------------- against production
def test_flexible_up_agrees_with_production(flexible_up):
    st, prod, aug = flexible_up
    diffs = _compare(prod, aug)
    print("\nflexible, up, T = 10 s: max |Δ| / peak:",
          {k: np.array2string(v, precision=2) for k, v in diffs.items()})
    for k, v in diffs.items():
        assert np.all(v < REL_TOL), (k, v)
    np.testing.assert_allclose(aug["theta"], prod.theta, rtol=0, atol=1e-9)
    assert aug["drift_m"].max() < DRIFT_TOL_M
    assert aug["drift_rad"].max() < DRIFT_TOL_M / 20.0  # radians, over the boom length
    # the rope tension, and F_A of eq. (21) from the augmented joint forces
    assert _rel_diff(prod.rope_tension_N, aug["rope_tension_N"]) < REL_TOL
    F_A = _augmented_F_A(aug)
    assert np.max(np.abs(F_A - prod.F_A_N)) < REL_TOL * np.max(np.abs(prod.F_A_N))


#: F_A and sector moments of the chart path against the augmented form, in units of the hook
#: load's weight (measured 2026-12-17, flexible 10 s up: see the tests)
CHART_PATH_TOL_OF_LOAD = 1e-6


def test_chart_F_A_path_agrees_with_augmented(model, flexible_up):
    """The F_A the chart searches on: ``simulate_batch(..., jack_only=True)`` on the compiled
    engine (its mass-point resultants, d'Alembert about the tipping edge) against eq. (21) of
    the augmented form's joint forces: independent of both of the production's F_A (compiled
    resultants and simulate()'s numpy F_A), which are otherwise only compared with each other."""
    st, prod, aug = flexible_up
    assert st.engine == "compiled"
    t, _, FA = simulate_batch(model, st, [LOAD_KN], jack_only=True)
    np.testing.assert_array_equal(t, aug["t"])
    err = np.max(np.abs(FA[0] - _augmented_F_A(aug)))
    print(f"\nchart F_A path vs augmented: {err / (LOAD_KN * 1e3):.2e} of the load")
    assert err < CHART_PATH_TOL_OF_LOAD * LOAD_KN * 1e3


def test_sector_moments_agree_with_augmented(model, flexible_up):
    """The slewing-sector path (:func:`charts.sectors.slew_axis_loads`: the compiled
    ``chassis_moments_about`` of simulate_batch at the slew axis and 1 m beyond) against the
    moments of the augmented joint forces: the vertical force V and the moment M_S about the
    slew axis at ground height."""
    st, _, aug = flexible_up
    geo = model.geometry
    P = (geo.slew_axis_x, geo.jack_front[1])
    _, V, M_S = slew_axis_loads(model, st, [LOAD_KN])
    M_aug = _augmented_moment(aug, P)
    V_aug = M_aug - _augmented_moment(aug, (P[0] + 1.0, P[1]))
    W = LOAD_KN * 1e3
    err_M, err_V = np.max(np.abs(M_S[0] - M_aug)), np.max(np.abs(V[0] - V_aug))
    print(f"\nsector path vs augmented: M_S {err_M / W:.2e} m x load, V {err_V / W:.2e} of the load")
    assert np.max(np.abs(M_aug)) > 10 * W  # a moment of metres times the load: not trivial
    assert err_M < CHART_PATH_TOL_OF_LOAD * W * 1.0  # per metre of arm
    assert err_V < CHART_PATH_TOL_OF_LOAD * W


def test_flexible_dynamics_is_not_trivial(flexible_up):
    """The comparison is meaningful: the boom vibrates and the load swings."""
    _, prod, aug = flexible_up
    eta = aug["eta"]
    assert np.ptp(eta[:, 2]) > 0.1 * np.abs(eta[0, 2])
    assert np.abs(aug["swing_rad"]).max() > 0.01
    assert aug["piston_force_N"].max() > 2 * aug["piston_force_N"].min() > 0


@pytest.mark.parametrize("direction", ["up", "down"])
def test_rigid_boom_agrees_with_production(rigid_runs, direction):
    st, prod, aug = rigid_runs[direction]
    assert aug["eta"].shape[1] == 0
    diffs = _compare(prod, aug)
    print(f"\nrigid, {direction}, T = 10 s: max |Δ| / peak:",
          {k: np.array2string(v, precision=2) for k, v in diffs.items()})
    for k, v in diffs.items():
        assert np.all(v < REL_TOL), (k, v)
    assert aug["drift_m"].max() < DRIFT_TOL_M
    lo, hi = aug["system"].model.theta_range_rad
    assert math.isclose(aug["theta"][-1], hi if direction == "up" else lo, abs_tol=1e-9)


HEAVY_KN = 150.0
WINDOW_S = 1.2  # the augmented form integrates explicitly (DOP853): ~3 s of CPU per second


@pytest.mark.parametrize("direction", ["up", "down"])
def test_second_order_heavy_load_agrees_with_production(cfg, model, direction):
    """The second-order boom at 150 kN, T = 10 s, the first 1.2 s (the ramp, which decides the
    large radii): the augmented form (absolute coordinates, multipliers; it shares only the
    foreshortening integrals G_g with the reduced solver) against the reduced equations.
    Measured ≤ 3e-8 of the peaks. The check sees the second-order terms: the linear boom's
    reduced run differs from it by > 1e-3 of the peaks (T = 30 s and the whole motion:
    benchmarks/crosscheck_augmented.py)."""
    from flexcrane_cli.model.crane import build_model

    assert model.boom.second_order
    st = settings_from_config(cfg, motion_time_s=T, load_kN=HEAVY_KN, direction=direction,
                              **PROD_TOL)
    prod = simulate(model, st)
    k = int(round(WINDOW_S / st.output_step_s)) + 1
    aug = run_augmented(model, st, prod.t[:k])
    for q in ("piston_force_N", "F_A0_N", "eta", "swing_rad"):
        p = getattr(prod, q)[:k]
        assert np.all(_rel_diff(p, aug[q]) < REL_TOL), q
    # the chart's F_A path (compiled resultants) on the same window
    _, _, FA = simulate_batch(model, st, [HEAVY_KN], jack_only=True)
    assert np.max(np.abs(FA[0, :k] - _augmented_F_A(aug))) < CHART_PATH_TOL_OF_LOAD * HEAVY_KN * 1e3
    lin = build_model(cfg.model_copy(update={"boom": cfg.boom.model_copy(update={"theory": "linear"})}))
    plin = simulate(lin, st)
    assert _rel_diff(plin.F_A0_N[:k], aug["F_A0_N"]).max() > 1e3 * REL_TOL


def test_output_rows_are_consistent():
    assert sorted(np.concatenate([LENGTH_ROWS, ANGLE_ROWS]).tolist()) == list(range(N_CONSTRAINTS))
