"""The slewing motion with the load swinging (docs/slewing_motion.md): each piece against
something independent — closed-form statics about every edge, the conical pendulum of a steady
slew, the load's energy balance, the planar eq. (21), a separately written Newton–Euler model
(tests/references/slew_newton_euler.py) and the full-FE lateral statics of the boom."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from flexcrane_cli.dynamics.simulate import settings_from_config, simulate
from flexcrane_cli.dynamics.slew_motion import (build_slew_crane, slew_profile,
                                                slew_settings_from_config)
from flexcrane_cli.dynamics.slew_simulate import simulate_slew
from flexcrane_cli.geometry.footprint import footprint_from_config, support_edges
from flexcrane_cli.model.crane import build_model

R_45 = 19.5 * math.cos(math.radians(45.0)) - 1.83  # θ = 45°: R = 11.959 m


@pytest.fixture(scope="module")
def fp(cfg):
    return footprint_from_config(cfg)


@pytest.fixture(scope="module")
def rigid(model):
    return model.as_rigid()


def hand_static_margins(cfg, model, psi, radius_m, load_kN):
    """Closed form, rigid crane at rest at slew angle ψ, rope vertical: every weight at its plan
    position S + (x − x_S) u(ψ), the carrier's at its centre; margin about edge e =
    Σ W_i (−n_e·(r_i − P_e)) (front, left, rear, right); ψ may be an array."""
    f, geo, g = cfg.footprint, model.geometry, model.gravity
    xS = cfg.points.slew_axis_x_m
    th = float(geo.theta_at_radius(radius_m))
    b = model.boom
    weights = [(m * g, geo.A0[0] + s * math.cos(th)) for m, s in zip(b.fe.cloud_m, b.fe.cloud_s)]
    ang = th + model.bracket_angle_rad
    weights.append((model.bracket.mass_kg * g, geo.A0[0] + model.bracket.centroid_m * math.cos(ang)))
    D = geo.eye_position(th)
    s = math.hypot(D[0] - geo.B0[0], D[1] - geo.B0[1])
    ex = (D[0] - geo.B0[0]) / s
    head = s - geo.piston_length
    weights += [(model.piston.mass_kg * g, geo.B0[0] + (head + model.piston.centroid_m) * ex),
                (model.cylinder.mass_kg * g, geo.B0[0] + model.cylinder.centroid_m * ex),
                (model.oil_density * model.oil_area_m2 * head * g, geo.B0[0] + head / 2 * ex),
                (f.superstructure_weight_N, f.superstructure_cg_x_m),
                (load_kN * 1e3, geo.A0[0] + geo.tip_station * math.cos(th))]
    S = np.array([xS, f.slew_axis_y_m])
    psi = np.asarray(psi, float)
    u = np.stack([np.cos(psi), np.sin(psi)], -1)  # (..., 2)
    w_car = cfg.chassis.weight_N - f.superstructure_weight_N
    car = np.array([(cfg.chassis.weight_N * cfg.points.chassis_cg_x_m
                     - f.superstructure_weight_N * f.superstructure_cg_x_m) / w_car, f.carrier_cg_y_m])
    edges = support_edges(np.array([f.jack_front_right_m, f.jack_front_left_m, f.jack_rear_left_m,
                                    f.jack_rear_right_m]))
    W = np.array([w for w, _ in weights])
    X = np.array([x for _, x in weights]) - xS
    out = []
    for P, n in zip(edges.point_m, edges.normal):
        out.append(-(W * ((S - P) @ n)).sum() - (W * X).sum() * (u @ n) - w_car * (n @ (car - P)))
    return np.stack(out, -1)


@pytest.mark.parametrize("psi_deg", [0.0, 63.0, 90.0, 200.0])
def test_no_slew_gives_the_static_margins_exactly(cfg, rigid, fp, psi_deg):
    """Δψ = 0: at rest at ψ for the whole run, every edge's margin is the closed form."""
    psi = math.radians(psi_deg)
    cr = build_slew_crane(rigid, fp, 8.0, cfg)
    st = replace(slew_settings_from_config(cfg, 8.0, 4.0, 30.0), slew_from_rad=psi, slew_to_rad=psi,
                 dwell_s=1.0)
    res = simulate_slew(cr, st)
    hand = hand_static_margins(cfg, rigid, psi, 8.0, 30.0)
    scale = np.abs(hand).max()
    assert np.abs(res.margins_Nm - hand[None]).max() < 1e-9 * scale
    assert np.abs(res.swing_angles_rad()[2]).max() < 1e-12


def test_slow_slew_converges_to_the_static_margins_as_1_over_T2(cfg, rigid, fp):
    """0 → 90° in T with ramps T/4 (all accelerations ∝ 1/T²): the margins about every edge at
    every step approach the closed-form static margins at ψ(t), the error falling 4× per
    doubling of T (order 2 from three T)."""
    cr = build_slew_crane(rigid, fp, 10.0, cfg)
    errors = []
    for T in (120.0, 240.0, 480.0):
        st = replace(slew_settings_from_config(cfg, 10.0, T, 30.0), ramp_s=T / 4, dwell_s=0.0,
                     output_step_s=0.4, rtol=1e-10, atol=1e-12)
        res = simulate_slew(cr, st)
        hand = hand_static_margins(cfg, rigid, res.psi, 10.0, 30.0)
        errors.append(np.abs(res.margins_Nm - hand).max() / np.abs(hand).max())
    order = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(order - 2.0) < 0.15), (errors, order)
    assert errors[-1] < 5e-5


def test_steady_slew_swings_the_load_out_as_a_conical_pendulum(cfg, rigid, fp):
    """Constant slew rate ω after the ramp: tan β = ω² (R_tip + ℓ sin β) / g. A viscous damping
    of the swing relative to the turning frame (1/s: it vanishes in the steady state, so it does
    not move it) removes the start transient within the 67 s of constant rate."""
    cr = build_slew_crane(rigid, fp, R_45, cfg)
    omega, ramp, T = 0.25, 3.0, 75.0
    st = replace(slew_settings_from_config(cfg, R_45, T, 30.0), slew_from_rad=0.0,
                 slew_to_rad=omega * (T - ramp), ramp_s=ramp, dwell_s=0.0, rtol=1e-11, atol=1e-13,
                 output_step_s=0.5, swing_damping_per_s=1.0)
    res = simulate_slew(cr, st)
    i = int(np.argmin(np.abs(res.t - 70.0)))
    assert res.psi_dot[i] == pytest.approx(omega, rel=1e-12)
    e = res.rope_dir[i]
    beta = math.atan2(e[0], -e[2])
    assert abs(e[1]) < 1e-7 * abs(e[0])  # no tangential lag in the steady state
    R_tip = cr.tip_r0[0]
    rhs = omega**2 * (R_tip + cr.rope_length_m * math.sin(beta)) / cr.gravity
    assert math.tan(beta) == pytest.approx(rhs, rel=1e-6)
    assert 0.05 < beta < 0.1  # 4.5° outwards at 0.25 rad/s and 12 m


def _simpson(t, f, breaks):
    """∫ f dt by Simpson's rule on each segment between the breakpoints (on the grid)."""
    total = np.zeros(len(t))
    for a, b in zip(breaks[:-1], breaks[1:]):
        i0, i1 = int(np.argmin(np.abs(t - a))), int(np.argmin(np.abs(t - b)))
        assert (i1 - i0) % 2 == 0 and abs(t[i0] - a) < 1e-9 and abs(t[i1] - b) < 1e-9
        h = t[i0 + 1] - t[i0]
        for j in range(i0 + 2, i1 + 1, 2):
            total[j] = total[j - 2] + h / 3 * (f[j - 2] + 4 * f[j - 1] + f[j])
        total[i0 + 1:i1:2] = np.nan  # odd points: not on the rule's panels
    return total


def test_load_energy_balance_with_the_rope_work(cfg, rigid, fp):
    """Slew 0 → 90° in 10 s and 5 s at rest: the change of the load's kinetic plus potential
    energy equals the work of the rope force on it, −∫ T e·v dt, to 1e-8 of g·ℓ (per unit
    mass). The velocity is checked against finite differences of the fixed-frame position."""
    cr = build_slew_crane(rigid, fp, R_45, cfg)
    st = replace(slew_settings_from_config(cfg, R_45, 10.0, 30.0), dwell_s=5.0, rtol=1e-12,
                 atol=1e-14, output_step_s=0.01)
    res = simulate_slew(cr, st)
    m = res.load_mass_kg
    v = res.load_v
    E = 0.5 * (v * v).sum(1) + cr.gravity * res.load_r[:, 2]
    power = -(res.tension_N / m) * (res.rope_dir * v).sum(1)
    prof = slew_profile(st)
    work = _simpson(res.t, power, [0.0, prof.t1, prof.t2, st.slew_time_s, res.t[-1]])
    ok = np.isfinite(work)
    scale = cr.gravity * cr.rope_length_m
    assert np.abs(E[ok] - E[0] - work[ok]).max() < 1e-8 * scale
    assert np.abs(work[ok]).max() > 1e-3 * scale  # the rope does work: the check is not empty
    pos = res.fixed(res.load_r, offset=True)
    vel = res.fixed(res.load_v)
    fd = (pos[2:] - pos[:-2]) / (res.t[2:] - res.t[:-2])[:, None]
    assert np.abs(fd - vel[1:-1]).max() < 2e-4 * np.abs(vel).max()


def test_front_edge_at_rest_is_the_planar_eq21(cfg, fp):
    """ψ = 0, at rest: the front-edge margin equals A·F_A of the planar model's Newton–Euler
    joint forces and eq. (21), rigid and flexible (linear boom: the same static sag)."""
    lin = cfg.model_copy(update={"boom": cfg.boom.model_copy(update={"theory": "linear"})})
    for model in (build_model(cfg, rigid=True), build_model(lin)):
        theta = float(model.geometry.theta_at_radius(R_45))
        planar = simulate(model, replace(settings_from_config(cfg, motion_time_s=2.0, load_kN=30.0),
                                         motion_kind="rest", theta_chart_rad=theta, dwell_s=2.0))
        cr = build_slew_crane(model, fp, R_45, lin, lateral_modes=2)
        st = replace(slew_settings_from_config(lin, R_45, 4.0, 30.0), slew_to_rad=0.0, dwell_s=0.0)
        res = simulate_slew(cr, st)
        A = model.geometry.arm_jacks_m
        assert res.margins_Nm[0, 0] == pytest.approx(A * planar.F_A_N[0], rel=1e-9)
        assert np.ptp(res.margins_Nm[:, 0]) < 1e-7 * res.margins_Nm[0, 0]  # static equilibrium


def test_independent_newton_euler_reference(cfg, rigid, fp):
    """COLES 930, θ = 45° (R = 11.96 m), slew 0 → 90° in 10 s, 1.5 s ramps, 5 s at rest: the
    load swing (radial, tangential) and the four edge margins over time agree with a
    separately written fixed-frame Newton–Euler model (rope as a multiplier, the superstructure
    as one rigid body with its inertia tensor, the rope force on the tip)."""
    from tests.references.slew_newton_euler import simulate_reference

    cr = build_slew_crane(rigid, fp, R_45, cfg)
    st = replace(slew_settings_from_config(cfg, R_45, 10.0, 30.0), rtol=1e-10, atol=1e-12,
                 output_step_s=0.05)
    assert (st.ramp_s, st.dwell_s, math.degrees(st.slew_to_rad)) == (1.5, 5.0, 90.0)
    res = simulate_slew(cr, st)
    ref = simulate_reference(cfg, rigid, R_45, 0.0, math.pi / 2, 10.0, 1.5, 5.0, 30.0, res.t,
                             rtol=1e-10, atol=1e-12)
    rad, tan, _ = res.swing_angles_rad()
    assert np.abs(rad).max() > 0.1 and np.abs(tan).max() > 0.1  # it swings both ways (~10°)
    assert np.abs(rad - ref["swing_radial_rad"]).max() < 1e-8
    assert np.abs(tan - ref["swing_tangential_rad"]).max() < 1e-8
    scale = np.abs(ref["margins_Nm"]).max()
    assert np.abs(res.margins_Nm - ref["margins_Nm"]).max() < 1e-8 * scale
    assert res.tension_N == pytest.approx(ref["tension_N"], rel=1e-8)


def test_lateral_sway_matches_the_full_fe_statics(cfg, model, fp):
    """A slow start ramp (4 s; the lateral mode at ~2 Hz follows quasi-statically) with a
    negligible load: the tip's lateral deflection at the ramp's peak acceleration ψ̈ equals the
    full lateral FE's static deflection under the boom's own tangential inertia load
    m ψ̈ ρ (with the weight's geometric stiffness), to 1 % with 6 lateral modes."""
    from flexcrane_cli.dynamics.modal import axial_force_parts
    from flexcrane_cli.model.lateral import cantilever_dofs

    cr = build_slew_crane(model, fp, 10.0, cfg, lateral_modes=6)
    st = replace(slew_settings_from_config(cfg, 10.0, 8.0, 1e-3), ramp_s=4.0, dwell_s=0.0)
    res = simulate_slew(cr, st)
    i = int(np.argmax(res.psi_ddot))
    w_tip = res.tip_r[i, 1] - cr.tip_r0[1]
    fe = cr.lateral.fe
    rho = cr.cloud_r0[:, 0]
    load = np.einsum("g,gd->d", -cr.cloud_m * res.psi_ddot[i] * rho, fe.cloud_S[:, 1, :])
    Gm, _, _ = axial_force_parts(model.boom.fe)
    K = fe.stiffness - (model.gravity * math.sin(cr.theta_rad)) * Gm
    dofs = cantilever_dofs(fe)
    d = np.zeros(fe.n_dof)
    d[dofs] = np.linalg.solve(K[np.ix_(dofs, dofs)], load[dofs])
    assert w_tip < -0.01  # the tip lags behind the turning boom
    assert w_tip == pytest.approx(d[fe.n_dof - 2], rel=0.01)


def test_lateral_second_moment_of_a_box_is_the_closed_form():
    """I_lat of a b × h box (wall t, no chamfer), bending out of the plane of h:
    (h b³ − (h − 2t)(b − 2t)³) / 12; the in-plane one is the transposed formula."""
    from flexcrane_cli.model.sections import lateral_section_properties, section_properties

    h, b, t = 0.55, 0.30, 0.012
    A, I_lat = lateral_section_properties("box", h, b, t, 0.0)
    _, I_in = section_properties("box", h, b, t, 0.0)
    assert I_lat[0] == pytest.approx((h * b**3 - (h - 2 * t) * (b - 2 * t) ** 3) / 12, rel=1e-12)
    assert I_in[0] == pytest.approx((b * h**3 - (b - 2 * t) * (h - 2 * t) ** 3) / 12, rel=1e-12)
    assert A[0] == pytest.approx(h * b - (h - 2 * t) * (b - 2 * t), rel=1e-12)


def test_uniform_lateral_cantilever_frequencies(cfg):
    """A uniform boom clamped at A0: the lateral modes' frequencies are the Euler–Bernoulli
    cantilever's, (β_n L)² / (2π L²) √(E I_lat / μ), β_n L = 1.8751, 4.6941, 7.8548 (0.5 %
    with 24 elements)."""
    from flexcrane_cli.model.beam import BoomSpec
    from flexcrane_cli.model.lateral import lateral_boom
    from flexcrane_cli.model.sections import lateral_section_properties

    base = BoomSpec.from_config(cfg)
    h, b = 0.5, 0.35
    spec = replace(base, station_s_m=(0.0, base.length_m), station_height_m=(h, h),
                   station_width_m=(b, b), breakpoints_m=(0.0, base.interface_station_m, base.length_m),
                   elements_per_segment=(8, 16), node_stations_m=())
    lat = lateral_boom(spec, 3, 0.0)
    A, I = lateral_section_properties(spec.shape, h, b, spec.wall_thickness_m, spec.chamfer_m)
    mu, L = spec.density_kg_m3 * A[0], spec.length_m
    exact = [(bl**2) / (2 * math.pi * L**2) * math.sqrt(spec.youngs_modulus_Pa * I[0] / mu)
             for bl in (1.8751, 4.6941, 7.8548)]
    np.testing.assert_allclose(lat.frequency_Hz, exact, rtol=5e-3)


@pytest.mark.parametrize("profile", ["cycloidal", "trapezoidal"])
def test_compiled_right_hand_side_is_the_numpy_form(cfg, model, rigid, fp, profile):
    """The integrator's compiled right-hand side (dynamics/slew_compiled.py) against the numpy
    form of the same equations, rigid and flexible (in-plane and lateral modes, geometric
    stiffness), at random states, in every phase of the profile (a second implementation,
    bookkeeping for the equations themselves)."""
    from flexcrane_cli.dynamics.slew_simulate import SlewEquations

    rng = np.random.default_rng(7)
    for m in (rigid, model):
        cr = build_slew_crane(m, fp, 9.0, cfg, lateral_modes=2)
        st = replace(slew_settings_from_config(cfg, 9.0, 10.0, 40.0), profile=profile,
                     swing_damping_per_s=0.3, dwell_s=3.0)
        eqs = SlewEquations(cr, st, np.array([2500.0, 4000.0]))
        x = (eqs.initial_state() + 0.05 * rng.standard_normal((2, eqs.k))).ravel()
        for t in (0.0, 0.4, 1.5, 5.0, 9.2, 10.0, 12.0):
            a, b = eqs.rhs(t, x), eqs.rhs_numpy(t, x)
            assert np.abs(a - b).max() < 1e-11 * np.abs(b).max()


def test_slewing_to_the_right_mirrors_slewing_to_the_left(cfg, rigid, fp):
    """The footprint is symmetric about the boom plane at ψ = 0: a slew 0 → −90° gives the right
    edge the left edge's moments of the slew 0 → +90° (front and rear unchanged), and the load's
    swing mirrored (tangential sign flipped)."""
    cr = build_slew_crane(rigid, fp, 12.0, cfg)
    st = replace(slew_settings_from_config(cfg, 12.0, 10.0, 30.0), rtol=1e-10, atol=1e-12)
    left = simulate_slew(cr, st)
    right = simulate_slew(cr, replace(st, slew_to_rad=-st.slew_to_rad))
    scale = np.abs(left.margins_Nm).max()
    assert np.abs(right.margins_Nm[:, [0, 3, 2, 1]] - left.margins_Nm).max() < 1e-8 * scale
    (rl, tl, _), (rr, tr, _) = left.swing_angles_rad(), right.swing_angles_rad()
    assert np.abs(rr - rl).max() < 1e-9 and np.abs(tr + tl).max() < 1e-9


def test_flexible_energy_balance_with_the_drive_work(cfg, fp):
    """The flexible crane (in-plane and lateral modes, the weight's geometric stiffness, the
    load), undamped, slewing 0 → 90° in 4 s: the change of the whole system's energy (kinetic
    of every cloud point, rigid part, rod and the load; potential; elastic ½ qᵀ(K + K_G)q)
    equals the work of the slew drive, ∫ τ ψ̇ dt with τ = dH_z/dt the rate of the moving parts'
    angular momentum about the slew axis, to 1e-8 of that work."""
    from flexcrane_cli.dynamics.slew_motion import j3, j3sq

    c2 = cfg.model_copy(update={"boom": cfg.boom.model_copy(update={"damping_ratio": 0.0})})
    cr = build_slew_crane(build_model(c2), fp, 12.0, c2, lateral_modes=2)
    st = replace(slew_settings_from_config(c2, 12.0, 4.0, 30.0), dwell_s=0.0, rtol=1e-8,
                 atol=1e-10, output_step_s=0.005)
    res = simulate_slew(cr, st)
    q, qd, qdd, g = res.q, res.q_dot, res.q_ddot, cr.gravity
    w, wd = res.psi_dot[:, None, None], res.psi_ddot[:, None, None]
    rg = cr.cloud_r0[None] + np.einsum("gak,tk->tga", cr.cloud_N, q)
    vrel = np.einsum("gak,tk->tga", cr.cloud_N, qd)
    ag = (np.einsum("gak,tk->tga", cr.cloud_N, qdd) + 2 * w * j3(vrel) + wd * j3(rg)
          + w**2 * j3sq(rg))
    rp = cr.rigid
    J_z = (rp.J_kg_m2 * (1 - rp.axis[:, 2] ** 2)).sum()  # the rods' inertia about the vertical
    mL = res.load_mass_kg
    E = (0.5 * (cr.cloud_m * ((vrel + w * j3(rg)) ** 2).sum(-1)).sum(1)
         + g * (cr.cloud_m * rg[..., 2]).sum(1)
         + 0.5 * (rp.m_kg * (j3(rp.r_m) ** 2).sum(-1)).sum() * res.psi_dot**2
         + g * (rp.m_kg * rp.r_m[:, 2]).sum() + 0.5 * J_z * res.psi_dot**2
         + 0.5 * mL * (res.load_v**2).sum(1) + mL * g * res.load_r[:, 2]
         + 0.5 * np.einsum("ti,ij,tj->t", q, cr.stiffness(mL)[0], q))

    def cross_z(r, a):
        return r[..., 0] * a[..., 1] - r[..., 1] * a[..., 0]

    a_rigid = res.psi_ddot[:, None, None] * j3(rp.r_m)[None] + res.psi_dot[:, None, None] ** 2 * j3sq(rp.r_m)[None]
    tau = ((cr.cloud_m * cross_z(rg, ag)).sum(1) + (rp.m_kg * cross_z(rp.r_m[None], a_rigid)).sum(1)
           + mL * cross_z(res.load_r, res.load_a) + J_z * res.psi_ddot)
    prof = slew_profile(st)
    work = _simpson(res.t, tau * res.psi_dot, [0.0, prof.t1, prof.t2, st.slew_time_s])
    ok = np.isfinite(work)
    assert np.abs(work[ok]).max() > 1e5  # the drive does work (J)
    assert np.abs(E[ok] - E[0] - work[ok]).max() < 1e-8 * np.abs(work[ok]).max()


def test_second_order_sag_is_the_planar_models(cfg, model, fp):
    """boom.theory second_order: the slewing model's in-plane static sag (K + K_G of the weight
    and of the hook load, from the FE geometric stiffness) equals the planar model's P-δ sag
    (its foreshortening matrices G_w, G_C, another construction), and the lateral sag is zero."""
    from flexcrane_cli.dynamics.equations import static_equilibrium

    assert model.boom.second_order
    for R, W in ((4.0, 150.0), (12.0, 30.0)):
        cr = build_slew_crane(model, fp, R, cfg, lateral_modes=2)
        m = W * 1e3 / model.gravity
        q = cr.static_state(m)[0]
        eta = static_equilibrium(model, cr.theta_rad, m)[0]
        assert np.abs(q[:cr.n_in] - eta).max() < 1e-9 * np.abs(eta).max()
        assert np.abs(q[cr.n_in:]).max() == 0.0
