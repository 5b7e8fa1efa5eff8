"""The dynamics against independent quantities (MODEL.md §7)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from flexcrane_cli.dynamics import Drive, EquationsOfMotion, static_equilibrium
from flexcrane_cli.kinematics import rot
from flexcrane_cli.model import build_model
from flexcrane_cli.simulate import piston_motion, settings_from_config, simulate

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
    """Halving (and tenfold tightening) the tolerances moves the peak piston force < 0.1 %."""
    base = simulate(model, settings_from_config(cfg, motion_time_s=10.0, load_kN=32.4))
    tight = simulate(model, settings_from_config(cfg, motion_time_s=10.0, load_kN=32.4,
                                                 rtol=cfg.solver.rtol / 10, atol=cfg.solver.atol / 10))
    peak, peak_t = base.piston_force_N.max(), tight.piston_force_N.max()
    assert abs(peak - peak_t) / peak_t < 1e-3
    assert np.abs(base.F_A_N - tight.F_A_N).max() < 1e-3 * W_TEST


def test_rigid_and_flexible_close_at_30s(run):
    """Slow (30 s) motion: the flexible boom's F_A stays near the rigid one (paper's conclusion)."""
    flex, rigid = run(30.0, "up"), run(30.0, "up", rigid=True)
    assert np.abs(flex.F_A_N - rigid.F_A_N).max() < 0.1 * W_TEST


# --- the paper's observations (MODEL.md §7) ---------------------------------------------------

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
