"""The dynamics against independent quantities (docs/model.md §8)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from flexcrane_cli.dynamics.equations import Drive, EquationsOfMotion, static_equilibrium
from flexcrane_cli.geometry.linkage import rot
from flexcrane_cli.model.crane import build_model
from flexcrane_cli.dynamics.simulate import piston_motion, settings_from_config, simulate

W_TEST = 32.4e3  # N, the paper's test load


@pytest.mark.parametrize("T, direction", [(10.0, "up"), (10.0, "down"), (30.0, "up")])
def test_jack_reaction_eq21_equals_dalembert(run, T, direction):
    """F_A from the joint reactions (eq. 21) and from d'Alembert over all masses agree."""
    r = run(T, direction)
    err = np.abs(r.F_A_N - r.F_A_dalembert_N).max()
    assert err / W_TEST < 1e-6


@pytest.mark.parametrize("T, direction", [(10.0, "up"), (10.0, "down")])
def test_constraint_drift(run, T, direction):
    """The linkage closes: |B0D| from the boom angle equals the prescribed stroke."""
    assert run(T, direction).drift_m < 1e-8


@pytest.mark.parametrize("direction", ["up", "down"])
@pytest.mark.parametrize("rigid", [False, True])
def test_energy_balance(cfg_no_oil, cfg, direction, rigid):
    """Actuator work (piston + hoist winch) = Δ(kinetic + potential + elastic) + damping loss."""
    m = build_model(cfg_no_oil, rigid=rigid)
    r = simulate(m, settings_from_config(cfg, motion_time_s=10.0, direction=direction,
                                         load_kN=32.4, output_step_s=0.002))
    E = r.energy
    total = E["kinetic"] + E["potential"] + E["elastic"]
    work = cumulative_trapezoid(E["piston_power"] + E["winch_power"] - E["damping_power"], r.t,
                                initial=0.0)
    piston_work = abs(np.trapezoid(E["piston_power"], r.t))
    residual = np.abs(total - total[0] - work).max()
    assert residual < 0.005 * piston_work
    assert residual < 1e-4 * piston_work  # measured ~2e-6: trapezoid rule on 2 ms steps


def _static_jack_rear(model, theta, load_N, eta):
    """F_A at rest (independent of forces.py): chassis moment balance about jack B with every
    weight at its (deflected) position; rope vertical so the load weight acts at the tip."""
    g = model.gravity
    geo = model.geometry
    xB = geo.jack_front[0]
    b = model.boom
    R = rot(theta)
    q = np.stack([b.fe.cloud_s, 0 * b.fe.cloud_s], -1) + np.einsum("gck,k->gc", b.phi_cloud, eta)
    x_boom = geo.A0[0] + q @ R[0]
    moment = (b.fe.cloud_m * g * (x_boom - xB)).sum()
    ang = theta + model.bracket_angle_rad
    moment += model.bracket.mass_kg * g * (geo.A0[0] + model.bracket.centroid_m * np.cos(ang) - xB)
    D = geo.eye_position(theta)
    e = (D - np.asarray(geo.B0)) / np.linalg.norm(D - np.asarray(geo.B0))
    s = np.linalg.norm(D - np.asarray(geo.B0))
    x3 = s - geo.piston_length + model.piston.centroid_m
    moment += model.piston.mass_kg * g * (geo.B0[0] + x3 * e[0] - xB)
    moment += model.cylinder.mass_kg * g * (geo.B0[0] + model.cylinder.centroid_m * e[0] - xB)
    s_head = s - geo.piston_length
    moment += model.oil_density * model.oil_area_m2 * s_head * g * (geo.B0[0] + s_head / 2 * e[0] - xB)
    qC = np.array([geo.tip_station, 0.0]) + b.phi_tip @ eta
    moment += load_N * (geo.A0[0] + (R @ qC)[0] - xB)
    return (model.chassis_weight_N * geo.arm_chassis_m - moment) / geo.arm_jacks_m


@pytest.mark.parametrize("rigid", [True, False])
def test_slow_motion_reproduces_static_jack_reaction(cfg, model, rigid):
    """T = 300 s upward: F_A follows the static moment balance at each angle."""
    m = model.as_rigid() if rigid else model
    r = simulate(m, settings_from_config(cfg, motion_time_s=300.0, direction="up", load_kN=32.4,
                                         output_step_s=1.0))
    idx = np.searchsorted(r.t, np.arange(20.0, 281.0, 20.0))  # off the 15 s ramps
    mL = W_TEST / m.gravity
    static = np.array([_static_jack_rear(m, r.theta[i], W_TEST, static_equilibrium(m, r.theta[i], mL)[0])
                       for i in idx])
    assert np.abs(r.F_A_N[idx] - static).max() < 2e-3 * W_TEST


def test_rigid_piston_force_from_virtual_work(cfg, model):
    """Rigid boom, slow motion: piston force = Σ W_i dy_i/dθ / (ds/dθ) by finite differences of
    the positions (virtual work; the load stays at its height, its weight acts at the tip)."""
    m = model.as_rigid()
    r = simulate(m, settings_from_config(cfg, motion_time_s=300.0, direction="up", load_kN=32.4,
                                         output_step_s=1.0))
    geo, g = m.geometry, m.gravity

    def potential(th):
        b = m.boom
        V = g * (b.fe.cloud_m * (geo.A0[1] + b.fe.cloud_s * np.sin(th))).sum()
        ang = th + m.bracket_angle_rad
        V += g * m.bracket.mass_kg * (geo.A0[1] + m.bracket.centroid_m * np.sin(ang))
        D = geo.eye_position(th)
        s = np.linalg.norm(D - np.asarray(geo.B0))
        e = (D - np.asarray(geo.B0)) / s
        V += g * m.piston.mass_kg * (geo.B0[1] + (s - geo.piston_length + m.piston.centroid_m) * e[1])
        V += g * m.cylinder.mass_kg * (geo.B0[1] + m.cylinder.centroid_m * e[1])
        sh = s - geo.piston_length
        # oil weight: the column grows from B0; its virtual work is that of a body fixed to the tube
        return V, sh, e

    idx = np.arange(20, len(r.t) - 20, 25)
    h = 1e-6
    for i in idx:
        th = r.theta[i]
        (Vp, sh, e), (Vm, _, _) = potential(th + h), potential(th - h)
        dV = (Vp - Vm) / (2 * h)
        dyC = geo.tip_station * np.cos(th)
        ds = (geo.stroke_m(th + h) - geo.stroke_m(th - h)) / (2 * h)
        # oil column (fixed to the tube, turning with β): weight moment about B0 times dβ/dθ
        dbeta = (np.arctan2(*(geo.eye_position(th + h) - geo.B0)[::-1])
                 - np.arctan2(*(geo.eye_position(th - h) - geo.B0)[::-1])) / (2 * h)
        m_oil = m.oil_density * m.oil_area_m2 * sh
        dV_oil = m_oil * g * (sh / 2) * e[0] * dbeta
        F = (dV + dV_oil + W_TEST * dyC) / ds
        assert r.piston_force_N[i] == pytest.approx(F, rel=2e-4)


def test_starts_at_rest_in_equilibrium(cfg, model):
    """At t = 0 (zero speed and acceleration of the drive) the accelerations vanish."""
    st = settings_from_config(cfg, motion_time_s=10.0, load_kN=32.4)
    mot, th0, _ = piston_motion(model, st)
    mL = W_TEST / model.gravity
    eom = EquationsOfMotion(model, Drive(model, mot, th0), mL)
    n = model.boom.n_modes
    x = np.zeros(2 * (n + 1))
    x[:n] = static_equilibrium(model, th0, mL)[0]
    acc = eom.rhs(0.0, x)[n + 1:]
    assert np.abs(acc).max() < 1e-9


def test_batched_loads_equal_single(cfg, model):
    st = settings_from_config(cfg, motion_time_s=10.0)
    mot, th0, _ = piston_motion(model, st)
    drive = Drive(model, mot, th0)
    rng = np.random.default_rng(1)
    masses = np.array([1000.0, 3300.0, 5000.0])
    x = rng.normal(scale=0.05, size=(3, 2 * (model.boom.n_modes + 1)))
    batch = EquationsOfMotion(model, drive, masses).rhs(4.2, x.ravel()).reshape(3, -1)
    m = model.boom.n_modes + 1
    for k, mL in enumerate(masses):
        single = EquationsOfMotion(model, drive, mL).rhs(4.2, x[k])
        np.testing.assert_allclose(batch[k], single, rtol=1e-10, atol=1e-9)
        # the vectorised form used for post-processing (linear solve, no block elimination)
        qdd, _ = EquationsOfMotion(model, drive, masses).accelerations(
            np.array(4.2), x[k, :m][None], x[k, m:][None], load_mass=mL)
        np.testing.assert_allclose(qdd[0], single[m:], rtol=1e-10, atol=1e-9)


def test_converged_in_the_tolerances(cfg, model):
    """Tenfold tighter tolerances than the default rtol 1e-4 move the peak piston force < 1e-6
    (measured 1.4e-7, T = 10 s up, 2026-12-17) and F_A < 1e-4 of the load's weight (3.0e-5),
    at 10^(1/4) = 1.78 times the steps (measured 1.89: Radau IIA's error estimate is O(h⁴),
    h ∝ tol^(1/4)); halving: tests/test_compiled_engine.py. At the former default rtol 1e-5
    the bounds were 1e-7 and 1e-5 (measured 1e-8, 2.8e-6, steps × 1.79): ten times looser
    tolerances, ten times the change; the chart's own convergence: docs/numerics.md. A run
    deaf to the tolerances fails on the step count."""
    base = simulate(model, settings_from_config(cfg, motion_time_s=10.0, load_kN=32.4))
    tight = simulate(model, settings_from_config(cfg, motion_time_s=10.0, load_kN=32.4,
                                                 rtol=cfg.solver.rtol / 10, atol=cfg.solver.atol / 10))
    peak, peak_t = base.piston_force_N.max(), tight.piston_force_N.max()
    assert abs(peak - peak_t) / peak_t < 1e-6
    assert np.abs(base.F_A_N - tight.F_A_N).max() < 1e-4 * W_TEST
    assert 1.55 < tight.n_steps / base.n_steps < 2.05, (base.n_steps, tight.n_steps)


def test_rigid_and_flexible_close_at_30s(run):
    """Slow (30 s) motion: the flexible boom's F_A stays near the rigid one (paper's conclusion)."""
    flex, rigid = run(30.0, "up"), run(30.0, "up", rigid=True)
    assert np.abs(flex.F_A_N - rigid.F_A_N).max() < 0.1 * W_TEST


# --- the paper's observations (docs/model.md §8) ---------------------------------------------------

@pytest.mark.parametrize("T", [10.0, 30.0])
def test_piston_force_falls_as_the_boom_rises(run, T):
    r = run(T, "up")
    q = len(r.t) // 5
    means = [r.piston_force_N[k * q:(k + 1) * q].mean() for k in range(5)]
    assert all(a > b for a, b in zip(means, means[1:]))


@pytest.mark.parametrize("T", [10.0, 30.0])
def test_node3_deflection_order_1e_5(run, T):
    """Node 3 (G, between A0 and A) deflects ~1e-5 m: the foot span is very stiff."""
    d3 = np.abs(run(T, "up").node_deflection_m[:, 2]).max()
    assert 1e-6 < d3 < 1e-4


def test_node13_two_time_scales_and_chirp(run, model):
    """Tip response at 10 s: boom oscillation above 1.5 Hz whose frequency rises with θ (chirp),
    on top of a slow trend and load swing; deflections larger than at 30 s (paper Figs. 7–9)."""
    r10, r30 = run(10.0, "up"), run(30.0, "up")
    tip = r10.node_deflection_m[:, -1]
    t = r10.t
    detr = tip - np.polyval(np.polyfit(t, tip, 3), t)

    def dominant_Hz(mask):
        x = detr[mask] - detr[mask].mean()
        f = np.fft.rfftfreq(mask.sum(), t[1] - t[0])
        a = np.abs(np.fft.rfft(x * np.hanning(len(x))))
        return f[np.argmax(a[f > 0.5]) + np.count_nonzero(f <= 0.5)]

    early = (t > 1.0) & (t < 4.0)
    late = (t > 6.5) & (t < 9.0)
    f_early, f_late = dominant_Hz(early), dominant_Hz(late)
    assert f_early > 1.0 and f_late > 1.5
    assert f_late > f_early * 1.2  # the chirp
    osc10 = np.ptp(detr[early])
    detr30 = r30.node_deflection_m[:, -1] - np.polyval(np.polyfit(r30.t, r30.node_deflection_m[:, -1], 3), r30.t)
    assert osc10 > 2 * np.ptp(detr30[(r30.t > 1.5) & (r30.t < 12)])


def test_discontinuous_acceleration_lowers_capacity(run):
    """Paper's closing remark: a profile with jumps in the piston acceleration lowers the
    capacity. At the same peak acceleration (trapezoid with half the ramp of the cycloid) the
    minimum F_A drops, and the boom's own share of the dip (flexible − rigid) grows."""
    cyc, cyc_r = run(10.0, "up", ramp_s=1.0), run(10.0, "up", rigid=True, ramp_s=1.0)
    trap = run(10.0, "up", profile="trapezoidal", ramp_s=0.5)
    trap_r = run(10.0, "up", rigid=True, profile="trapezoidal", ramp_s=0.5)
    assert trap.F_A_N.min() < cyc.F_A_N.min() - 2e3
    dip_cyc = cyc.F_A_N.min() - cyc_r.F_A_N.min()
    dip_trap = trap.F_A_N.min() - trap_r.F_A_N.min()
    assert dip_trap < dip_cyc - 1e3


# --- verification that fails on injected errors ("honest verification") ---------------
def _energy_residuals(model, cfg, T=10.0, direction="up", rtol=1e-9):
    """Energy balance of a run (no oil): max |residual| over the run and per 0.5 s window, both
    relative to ∫|piston power|. Simpson quadrature on 2 ms steps: the residual is ~4e-11 (whole
    run) and ~6e-12 (window) at rtol 1e-9, 7e-11 / 6e-11 at rtol 1e-6; the trapezoid rule
    alone leaves ~2e-6, which hid the injected errors."""
    from scipy.integrate import cumulative_simpson

    r = simulate(model, settings_from_config(cfg, motion_time_s=T, direction=direction,
                                             load_kN=32.4, rtol=rtol, atol=1e-3 * rtol,
                                             output_step_s=0.002))
    E = r.energy
    total = E["kinetic"] + E["potential"] + E["elastic"]
    power = E["piston_power"] + E["winch_power"] - E["damping_power"]
    res = total - total[0] - cumulative_simpson(power, x=r.t, initial=0.0)
    scale = np.trapezoid(np.abs(E["piston_power"]), r.t)
    edges = np.arange(0, len(r.t), int(round(0.5 / 0.002)))
    return np.abs(res).max() / scale, np.abs(np.diff(res[edges])).max() / scale


ENERGY_LIMIT = 1e-8  # ≥ 100× the converged residual; b → −b gives 1.6e-4 (whole), 1.4e-4 (window)


def test_energy_balance_tight(cfg_no_oil):
    whole, window = _energy_residuals(build_model(cfg_no_oil), cfg_no_oil, rtol=1e-7)
    assert whole < ENERGY_LIMIT and window < ENERGY_LIMIT


def test_energy_balance_catches_a_sign_error(cfg_no_oil):
    """Injected error b → −b in the equations of motion (the energies are summed over the mass
    cloud, not from b): the balance fails by four orders of magnitude (default tolerances
    suffice to show it)."""
    from dataclasses import replace

    m = build_model(cfg_no_oil)
    wrong = replace(m, boom=replace(m.boom, b=-m.boom.b))
    whole, window = _energy_residuals(wrong, cfg_no_oil, rtol=1e-6)
    assert whole > 1e3 * ENERGY_LIMIT and window > 1e3 * ENERGY_LIMIT


def _generalised_force_residual(model, eom_model, cfg, t, q, qd, mL):
    """Kane's equations evaluated on the mass cloud (boom) and the load directly: for each mode
    Σ_g m_g Φ_gᵀ Rᵀ (a_g + g ŷ) + K η + D η̇ − Φ_Cᵀ Rᵀ F_rope, with the accelerations solved by
    the reduced equations of ``eom_model``. Zero (round-off) iff the reduced equations' inertia
    terms (b, c, G, M, P: precomputed invariants) are those of the mass cloud. The energy
    balance cannot see an error in a skew-symmetric (gyroscopic) term: it does no work."""
    from flexcrane_cli.dynamics.forces import boom_points

    st = settings_from_config(cfg, motion_time_s=10.0, load_kN=mL * model.gravity / 1e3)
    mot, th0, _ = piston_motion(model, st)
    drive = Drive(model, mot, th0)
    eom = EquationsOfMotion(eom_model, Drive(eom_model, mot, th0), mL)
    qdd, parts = eom.accelerations(t, q, qd, load_mass=mL)
    n = model.boom.n_modes
    b = model.boom
    th, thd, thdd = drive.boom(t)
    R = rot(th)
    pts = boom_points(model, R, th, thd, thdd, q[:, :n], qd[:, :n], qdd[:, :n])
    g = model.gravity
    fa = pts.m[..., None] * (pts.a + np.array([0.0, g]))  # (nt, ng, 2) world
    fa1 = np.einsum("tji,tgj->tgi", R, fa)  # in n¹
    inertia = np.einsum("tgc,gck->tk", fa1, b.phi_cloud)
    # load: p̈ from the tip's rotating-frame kinematics and the rope (independent of eom)
    ell, elld, elldd = drive.rope(th, thd, thdd)
    phi, phid, phidd = q[:, n], qd[:, n], qdd[:, n]
    xC = np.array([model.geometry.tip_station, 0.0]) + q[:, :n] @ b.phi_tip.T
    vC, aC = qd[:, :n] @ b.phi_tip.T, qdd[:, :n] @ b.phi_tip.T
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    aC1 = aC + 2 * thd[:, None] * vC @ J.T + thdd[:, None] * xC @ J.T - thd[:, None] ** 2 * xC
    e = np.stack([np.sin(phi), -np.cos(phi)], -1)
    et = np.stack([np.cos(phi), np.sin(phi)], -1)
    p_dd = (np.einsum("tij,tj->ti", R, aC1) + elldd[:, None] * e + 2 * (elld * phid)[:, None] * et
            + (ell * phidd)[:, None] * et - (ell * phid**2)[:, None] * e)
    F_rope = -mL * (p_dd + np.array([0.0, g]))
    F_rope1 = np.einsum("tji,tj->ti", R, F_rope)
    res = (inertia + q[:, :n] @ b.stiffness_modal.T + qd[:, :n] @ b.damping_modal.T
           - F_rope1 @ b.phi_tip)
    load_res = (et * (p_dd + np.array([0.0, g]))).sum(-1)
    scale = mL * g * np.abs(b.phi_tip).max()
    return np.abs(res).max() / scale, np.abs(load_res).max() / g


def _linear_theory(cfg):
    """The config with ``boom.theory: linear`` where that key exists (the sum below is the
    linear boom's: K η and the linear tip kinematics)."""
    if "theory" in type(cfg.boom).model_fields:
        return cfg.model_copy(update={"boom": cfg.boom.model_copy(update={"theory": "linear"})})
    return cfg


@pytest.mark.parametrize("error", [None, "b_sign", "gyro_half"])
def test_reduced_equations_equal_mass_cloud_forces(cfg, error):
    """Random states during the motion: the reduced equations satisfy Kane's equations summed
    over the mass cloud to round-off; injected errors (b → −b; G halved, i.e. the Coriolis
    term 2θ̇Gη̇ → θ̇Gη̇) fail it by many orders (a consistency check of the reduction, not of the
    physics — the physics is checked against the augmented form and the nonlinear reference)."""
    from dataclasses import replace

    cfg = _linear_theory(cfg)
    model = build_model(cfg)
    b = model.boom
    eom_model = {None: model, "b_sign": replace(model, boom=replace(b, b=-b.b)),
                 "gyro_half": replace(model, boom=replace(b, gyro=0.5 * b.gyro))}[error]
    rng = np.random.default_rng(7)
    n = b.n_modes
    t = np.array([0.5, 2.0, 5.0, 8.7, 9.5])
    q = rng.normal(scale=[0.3 * abs(x) + 1e-4 for x in static_equilibrium(model, 0.3, 3300.0)[0]]
                   + [0.05], size=(len(t), n + 1))
    qd = 20 * rng.normal(scale=np.abs(q).max(0), size=q.shape)
    boom_res, load_res = _generalised_force_residual(model, eom_model, cfg, t, q, qd, 3300.0)
    if error is None:
        assert boom_res < 1e-9 and load_res < 1e-12
    else:
        assert boom_res > 1e-5


def test_fast_jack_reaction_path_equals_eq21(cfg, model):
    """The sweep's fast F_A (time-invariant mass integrals, ``simulate_batch(jack_only=True)``)
    against eq. (21) from the joint reactions of ``simulate()`` on the same integration (one
    load: the same states), so the difference is the two post-processing paths only."""
    from flexcrane_cli.dynamics.simulate import simulate_batch

    for direction, w in (("up", 45.0), ("down", 20.0)):
        st = settings_from_config(cfg, motion_time_s=10.0, direction=direction, load_kN=w)
        _, _, FA = simulate_batch(model, st, [w], jack_only=True)
        single = simulate(model, st)
        assert np.ptp(single.F_A_N) > 0.2 * w * 1e3  # the motion matters
        assert np.abs(FA[0] - single.F_A_N).max() < 1e-8 * w * 1e3


def test_validity_warnings_name_the_first_step_the_angle_and_the_share():
    """simulate's and the slew's validity warnings (one shared writer): only the flags that
    are set, in a fixed order, from their first step, with the limits of the settings."""
    from types import SimpleNamespace

    from flexcrane_cli.dynamics.simulate import validity_warnings

    t = np.array([0.0, 0.5, 1.0, 1.5])
    angle = np.radians([10.0, 20.0, 30.0, 40.0])
    settings = SimpleNamespace(max_swing_deg=10.0, max_tip_deflection_fraction=0.02)
    flags = dict(large_deflection=np.array([False, False, True, True]),
                 large_swing=np.array([False, True, True, True]),
                 slack_rope=np.zeros(4, bool))
    assert validity_warnings(flags, settings, t, angle, "psi") == [
        "model validity: load swing above 10 deg from t = 0.50 s (psi = 20.0 deg), 75% of the steps",
        "model validity: tip deflection above 2% of the boom from t = 1.00 s (psi = 30.0 deg), "
        "50% of the steps"]
