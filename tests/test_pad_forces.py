"""Outrigger pad forces (issue 20, docs/lift_planning.md §1): a rigid carrier on four elastic
pads, checked against hand-worked statics, the weights of the crane, the planar jack
reactions of eq. (21) and a second (d'Alembert) formulation of a dynamic run."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flexcrane_cli.charts.outriggers import (carrier_load, pad_extremes, pad_history_N,
                                             planar_slew_axis_loads, static_carrier_load,
                                             static_pad_forces_N)
from flexcrane_cli.charts.sectors import slew_axis_loads
from flexcrane_cli.charts.slewing import Sector, footprint_from_config, standard_sectors
from flexcrane_cli.charts.standing import front_jack_reaction_at_rest_N
from flexcrane_cli.charts.tipping import moving_mass_moment_kg_m
from flexcrane_cli.dynamics.simulate import settings_from_config, simulate
from flexcrane_cli.geometry.footprint import Footprint
from flexcrane_cli.model.pads import PadSupport, carrier_load_from_edges, pad_forces_N, \
    pad_support_from_config

KN = 1e3
# a 6 m x 4 m rectangle: front right, front left, rear left, rear right (anticlockwise);
# its centre (1, 0), half spans a = 3 m (x), b = 2 m (y); the slew axis at the origin
RECT = np.array([(4.0, -2.0), (4.0, 2.0), (-2.0, 2.0), (-2.0, -2.0)])


def _hand_footprint() -> Footprint:
    """Carrier 100 kN at (1, 0); superstructure 50 kN turning, 1 m behind the slew axis."""
    return Footprint(RECT, 0.0, np.zeros(2), 0.0, 100 * KN, np.array([1.0, 0.0]),
                     np.array([50 * KN]), np.array([-1.0]))


def _hook_at(fp, load_kN, radius_m, psi_deg):
    """Pad forces (4,) with only the hook load on the 'moving bodies' (V = −W, M_S = −W R)."""
    W = load_kN * KN
    load = carrier_load(fp, np.array([[-W]]), np.array([[-W * radius_m]]))
    P, Q = load.at(np.array([[[math.radians(psi_deg)]]]))
    R, lifted = pad_forces_N(PadSupport.of(RECT), P, Q)
    return P[0, 0, 0], Q[0, 0, 0], R[0, 0, 0], int(lifted[0, 0, 0])


def test_hand_worked_four_pads_at_45_degrees():
    """20 kN at R = 6 m, slewed 45°, worked by hand:

        P = 100 + 50 + 20 = 170 kN
        Q = 100 (1, 0) + 50 · 1 (−cos45, −sin45) + 20 · 6 (cos45, sin45)
          = (149.497, 49.497) kN m,   c = Q / P = (0.87939, 0.29116) m
        e = c − (1, 0) = (−0.12061, 0.29116)   (from the pads' centre)
        rigid carrier, equal springs:  R_i = P/4 (1 + e_x x_i'/a² + e_y y_i'/b²)
        front right (3, −2): 42.5 (1 − 0.04020 − 0.14558) = 34.604 kN
        front left  (3,  2): 42.5 (1 − 0.04020 + 0.14558) = 46.979 kN
        rear left  (−3,  2): 42.5 (1 + 0.04020 + 0.14558) = 50.396 kN
        rear right (−3, −2): 42.5 (1 + 0.04020 − 0.14558) = 38.021 kN
    """
    P, Q, R, lifted = _hook_at(_hand_footprint(), 20.0, 6.0, 45.0)
    s = math.sqrt(0.5)
    Q_hand = np.array([100 * 1 + 50 * (-s) + 20 * 6 * s, 50 * (-s) + 20 * 6 * s])
    assert P == pytest.approx(170 * KN, rel=1e-12)
    np.testing.assert_allclose(Q, Q_hand * KN, rtol=1e-12)
    e = Q_hand / 170 - np.array([1.0, 0.0])
    x, y = RECT[:, 0] - 1.0, RECT[:, 1]
    by_hand = 170 / 4 * (1 + e[0] * x / 9 + e[1] * y / 4)
    np.testing.assert_allclose(R / KN, by_hand, rtol=1e-10)
    np.testing.assert_allclose(R / KN, [34.604, 46.979, 50.396, 38.021], atol=5e-4)
    assert lifted == -1  # all four in contact


def test_hand_worked_pad_lifts_at_45_degrees():
    """100 kN at 6 m, slewed 45°: the four-pad formula gives the rear right pad
    62.5 (1 − 0.3186 − 0.7778) < 0, so it lifts and the other three carry the load statically determinately:

        P = 250 kN, Q = (488.909, 388.909) kN m
        R_FR + R_FL + R_RL = 250
        4 R_FR + 4 R_FL − 2 R_RL = 488.909      (moment about the y axis)
        −2 R_FR + 2 R_FL + 2 R_RL = 388.909     (moment about the x axis)
        => R_RL = (1000 − 488.909) / 6 = 85.182, R_FL − R_FR = 109.273,
           R_FL = 137.045, R_FR = 27.773 kN
        the carrier's plane through the three settlements is at −24.09 (kN/k) under the
        rear right pad: it hangs free (no pull).
    """
    P, Q, R, lifted = _hook_at(_hand_footprint(), 100.0, 6.0, 45.0)
    s = math.sqrt(0.5)
    Qx, Qy = 100 - 50 * s + 600 * s, -50 * s + 600 * s
    four = 250 / 4 * (1 + (Qx / 250 - 1) * (-3) / 9 + (Qy / 250) * (-2) / 4)
    assert four < 0  # the four-pad formula would pull on the rear right pad
    R_RL = (1000 - Qx) / 6
    diff = (Qy - 2 * R_RL) / 2  # R_FL − R_FR
    R_FL = (250 - R_RL + diff) / 2
    R_FR = 250 - R_RL - R_FL
    np.testing.assert_allclose(R / KN, [R_FR, R_FL, R_RL, 0.0], rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(R / KN, [27.773, 137.045, 85.182, 0.0], atol=5e-4)
    assert lifted == 3
    w = np.array([R_FR, R_FL, R_RL])  # the plane through the three settlements (k = 1)
    A = np.column_stack([np.ones(3), RECT[:3]])
    gap = np.r_[1.0, RECT[3]] @ np.linalg.solve(A, w)
    assert gap == pytest.approx(-24.09, abs=0.01) and gap < 0


def test_given_stiffness():
    """Equal given stiffnesses are the default; a soft rear right pad (k → 0) carries nothing
    and the three others the statically determinate share; any stiffnesses keep the balance."""
    fp = _hand_footprint()
    load = carrier_load(fp, np.array([[-30 * KN]]), np.array([[-30 * KN * 6]]))
    P, Q = load.at(np.array([[[math.radians(30)]]]))
    equal = pad_forces_N(PadSupport.of(RECT), P, Q)[0]
    np.testing.assert_allclose(pad_forces_N(PadSupport.of(RECT, [5, 5, 5, 5]), P, Q)[0], equal)
    soft = pad_forces_N(PadSupport.of(RECT, [1, 1, 1, 1e-9]), P, Q)[0][0, 0, 0]
    A = np.vstack([np.ones(3), RECT[:3].T])  # Σ R = P, Σ R x = Q_x, Σ R y = Q_y, three pads
    three = np.linalg.solve(A, np.r_[P[0, 0, 0], Q[0, 0, 0]])
    np.testing.assert_allclose(soft, np.r_[three, 0.0], rtol=1e-6, atol=1e-3)
    stiff = pad_forces_N(PadSupport.of(RECT, [1, 3, 0.5, 2]), P, Q)[0][0, 0, 0]
    assert stiff.sum() == pytest.approx(P[0, 0, 0], rel=1e-12)
    np.testing.assert_allclose(stiff @ RECT, Q[0, 0, 0], rtol=1e-10)
    assert not np.allclose(stiff, equal[0, 0, 0], rtol=1e-3)


def test_outside_the_footprint_tips():
    """A load whose centre is outside the pads' polygon has no pad forces (NaN, lifted 4)."""
    _, _, R, lifted = _hook_at(_hand_footprint(), 400.0, 8.0, 90.0)
    assert lifted == 4 and np.isnan(R).all()


# --- the real crane --------------------------------------------------------------------------
def _moving_weight_N(cfg, model, theta):
    """g × every moving body's mass, from the config's closed forms (boom: the FE mass)."""
    p, c, b = cfg.piston, cfg.cylinder, cfg.bracket
    piston = p.density_kg_m3 * math.pi / 4 * (p.outer_diameter_m**2
                                              - (p.outer_diameter_m - 2 * p.wall_thickness_m)**2) * p.length_m
    tube = c.density_kg_m3 * math.pi / 4 * (c.outer_diameter_m**2 - c.inner_diameter_m**2) * c.length_m
    rod = b.density_kg_m3 * math.pi / 4 * b.diameter_m**2 * math.hypot(cfg.boom.bracket_station_m,
                                                                      b.eye_offset_m)
    oil_length = model.geometry.stroke_m(theta) - model.geometry.piston_length  # B0 to the head
    oil = c.oil_density_kg_m3 * math.pi / 4 * c.inner_diameter_m**2 * oil_length
    return cfg.gravity_m_s2 * (model.boom.mass_kg + rod + piston + tube + oil)


def test_at_rest_every_slew_angle_sums_moments_and_planar_pairs(cfg, model):
    """The crane at rest, 50 kN at R = 8 m, every 15° of slew:

    * Σ pads = chassis (carrier + superstructure, counterweight) + every moving body + hook;
    * at ψ = 0 the front pair is F_B and the rear pair F_A of the planar model (eq. (21) and
      its mirror about the rear jack, :mod:`charts.standing`, from the bodies' mass moments:
      another code path than the pads');
    * the moment about the slew axis: the carrier's weight where it stands plus the turning
      part's moment (its value at ψ = 0, from F_A and F_B) turned to ψ."""
    fp, sup = footprint_from_config(cfg), pad_support_from_config(cfg)
    rigid = model.as_rigid()
    geo = rigid.geometry
    th = float(geo.theta_at_radius(8.0))
    W = 50 * KN
    psi = np.radians(np.arange(0, 360, 15.0))
    R = static_pad_forces_N(rigid, fp, sup, th, 50.0, psi)  # (npsi, 4)
    total = cfg.chassis.weight_N + cfg.chassis.counterweight_N + _moving_weight_N(cfg, rigid, th) + W
    np.testing.assert_allclose(R.sum(1), total, rtol=1e-9)
    F_B = float(front_jack_reaction_at_rest_N(rigid, th, 50.0)[0])
    xB, xA = geo.jack_front[0], geo.jack_rear[0]
    x_tip = geo.A0[0] + geo.tip_station * math.cos(th)
    F_A = (rigid.chassis_weight_N * (geo.chassis_cg_x - xB)
           + rigid.gravity * float(moving_mass_moment_kg_m(rigid, th, xB)[0]) + W * (x_tip - xB)) / (xA - xB)
    assert F_A + F_B == pytest.approx(total, rel=1e-9)
    assert R[0, 0] + R[0, 1] == pytest.approx(F_B, rel=1e-9)  # front pair
    assert R[0, 2] + R[0, 3] == pytest.approx(F_A, rel=1e-9)  # rear pair
    # the carrier: chassis.weight_N − superstructure at x_car (ψ = 0 keeps eq. (21)'s weight)
    f = cfg.footprint
    W_car = cfg.chassis.weight_N - f.superstructure_weight_N
    x_car = (cfg.chassis.weight_N * cfg.points.chassis_cg_x_m - f.superstructure_weight_N
             * f.superstructure_cg_x_m) / W_car
    assert (W_car, x_car) == pytest.approx((120e3, 1.45))
    S = np.array([cfg.points.slew_axis_x_m, f.slew_axis_y_m])
    M_turn = F_B * (xB - S[0]) + F_A * (xA - S[0]) - W_car * (x_car - S[0])  # at ψ = 0
    moment = R @ (fp.jacks_xy_m - S)  # (npsi, 2): Σ R_i (p_i − S)
    expect = W_car * (np.array([x_car, f.carrier_cg_y_m]) - S) + M_turn * np.column_stack(
        [np.cos(psi), np.sin(psi)])
    np.testing.assert_allclose(moment, expect, rtol=1e-9, atol=1e-6 * total)


@pytest.fixture(scope="module")
def luffing(cfg, model):
    """One rigid run, 12 kN, 10 s up (it stands at every slew angle): its result and the
    d'Alembert resultants."""
    rigid = model.as_rigid()
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up", load_kN=12.0)
    res = simulate(rigid, st)
    th, V, M = slew_axis_loads(rigid, st, [12.0])  # compiled d'Alembert of every mass point
    return rigid, res, V[0], M[0]


@pytest.mark.parametrize("psi_deg", [0.0, 45.0, 90.0, 160.0, 300.0])
def test_dynamic_run_pads_balance_the_dalembert_forces(cfg, luffing, psi_deg):
    """Over a whole run (12 kN, 10 s up, rigid), at each slew angle: the pad forces of
    ``simulate`` (from the joint forces at A0 and B0, eq. (21)'s path) balance the inertia
    and weight forces of every mass point (d'Alembert, the compiled resultants): Σ R = carrier
    + turning weights − V, and their moment about the slew axis. At ψ = 0 the pairs are F_B
    and F_A (bookkeeping: the same joint forces) and the rear pair is d'Alembert's F_A."""
    rigid, res, V_dal, M_dal = luffing
    fp = footprint_from_config(cfg)
    V, M = planar_slew_axis_loads(rigid, res.F_A0_N, res.F_B0_N)
    R = pad_history_N(cfg, math.radians(psi_deg), V, M)
    assert np.isfinite(R).all()
    Wt = fp.turning_weights_N
    scale = cfg.chassis.weight_N
    np.testing.assert_allclose(R.sum(1), fp.carrier_weight_N + Wt.sum() - V_dal, atol=1e-6 * scale)
    M_tot = M_dal - (Wt * (fp.turning_x_m - fp.slew_axis_x_plane_m)).sum()
    u = np.array([math.cos(math.radians(psi_deg)), math.sin(math.radians(psi_deg))])
    S = fp.slew_axis_xy_m
    expect = fp.carrier_weight_N * (fp.carrier_cg_xy_m - S)[None] - M_tot[:, None] * u[None]
    np.testing.assert_allclose(R @ (fp.jacks_xy_m - S), expect, atol=1e-6 * scale * 5)
    if psi_deg == 0.0:
        np.testing.assert_allclose(R[:, 0] + R[:, 1], res.F_B_N, atol=1e-6 * scale)  # bookkeeping
        np.testing.assert_allclose(R[:, 2] + R[:, 3], res.F_A_N, atol=1e-6 * scale)  # bookkeeping
        np.testing.assert_allclose(R[:, 2] + R[:, 3], res.F_A_dalembert_N, atol=1e-5 * scale)


def test_slew_run_pads_balance_its_resultant(cfg, model):
    """A slew (rigid, 15 kN at 10 m, 0° to 90° in 6 s): the pad forces from the four edge
    moments sum to the carrier's weight minus the resultant of every moving and turning mass
    (3-D, d'Alembert) and balance its moment about the slew axis at ground height."""
    from flexcrane_cli.dynamics.slew_motion import build_slew_crane, slew_settings_from_config
    from flexcrane_cli.dynamics.slew_simulate import simulate_slew

    fp = footprint_from_config(cfg)
    cr = build_slew_crane(model.as_rigid(), fp, 10.0, cfg)
    st = slew_settings_from_config(cfg, 10.0, 6.0, load_kN=15.0, slew_from_rad=0.0,
                                   slew_to_rad=math.pi / 2, dwell_s=1.0)
    res = simulate_slew(cr, st)
    P, Q = carrier_load_from_edges(fp.jacks_xy_m, res.margins_Nm)
    R = pad_forces_N(pad_support_from_config(cfg), P, Q)[0]
    assert np.isfinite(R).all()  # it stands throughout
    F, M = res.fixed(res.force_fixed_N), res.fixed(res.moment_fixed_Nm)
    np.testing.assert_allclose(R.sum(1), fp.carrier_weight_N - F[:, 2], rtol=1e-9)
    S = fp.slew_axis_xy_m
    d = fp.jacks_xy_m - S
    # Σ (p − S) × R ẑ + M + (c − S) × (−W_car ẑ) = 0, per horizontal component
    c = fp.carrier_cg_xy_m - S
    np.testing.assert_allclose(R @ d[:, 1] + M[:, 0] - fp.carrier_weight_N * c[1], 0.0,
                               atol=1e-6 * cfg.chassis.weight_N)
    np.testing.assert_allclose(-(R @ d[:, 0]) + M[:, 1] + fp.carrier_weight_N * c[0], 0.0,
                               atol=1e-6 * cfg.chassis.weight_N)


def test_sector_extremes_are_the_exact_extremes(cfg, model, luffing):
    """The closed form over a sector (candidate angles) against a 0.05° grid, at rest at
    three radii and over a whole run: never below the grid's maximum, above it by no more
    than the grid's resolution allows."""
    fp, sup = footprint_from_config(cfg), pad_support_from_config(cfg)
    rigid = model.as_rigid()
    radii = np.array([6.0, 10.0, 14.0])
    th = rigid.geometry.theta_at_radius(radii)
    rest = static_carrier_load(rigid, fp, th, [80.0, 45.0, 28.0])
    rig, res, _, _ = luffing
    V, M = planar_slew_axis_loads(rig, res.F_A0_N, res.F_B0_N)
    run = carrier_load(fp, V[None, ::10], M[None, ::10])
    sectors = list(standard_sectors(fp).values()) + [Sector("a", math.radians(20), math.radians(70))]
    for load in (rest, run):
        for s in sectors:
            ex = pad_extremes(sup, fp, load, s)
            grid = np.linspace(s.lo_rad, s.hi_rad, int(math.degrees(s.hi_rad - s.lo_rad) / 0.05) + 2)
            P, Q = load.at(np.broadcast_to(grid, load.X0.shape[:-1] + grid.shape))
            F = pad_forces_N(sup, P, Q)[0]  # (..., nt, ngrid, 4)
            top = np.nanmax(F.reshape(F.shape[0], -1), -1)
            low = np.nanmin(F.reshape(F.shape[0], -1), -1)
            ok = ~ex.tips
            assert np.all(ex.max_N[ok] >= top[ok] - 1e-6)
            assert np.all(ex.max_N[ok] <= top[ok] * (1 + 1e-5) + 1e-6)
            assert np.all(ex.min_N[ok] <= low[ok] + 1e-6)
            assert np.all(ex.min_N[ok] >= low[ok] - 1e-5 * top[ok] - 1e-6)
