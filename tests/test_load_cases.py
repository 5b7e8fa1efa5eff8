"""Wind and an out-of-level stand (docs/load_cases.md §1, §2, §4): closed forms derived here,
independently of the product's code path; the energy balance with the wind's work in tilted
gravity; the slow motion against the static curve; zero wind and zero tilt change nothing, bit
for bit; the Python and compiled right-hand sides agree (bookkeeping)."""
from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import cumulative_trapezoid
from typer.testing import CliRunner

from flexcrane_cli.charts.tipping import (rigid_tipping_loads_kN, static_tipping_load_N,
                                          static_tipping_load_sagged_N)
from flexcrane_cli.cli import app
from flexcrane_cli.config.messages import ConfigError
from flexcrane_cli.config.reading import parse_config
from flexcrane_cli.dynamics.simulate import settings_from_config, simulate, simulate_batch
from flexcrane_cli.model.crane import build_model

ROOT = Path(__file__).resolve().parents[1]
BASE = yaml.safe_load((ROOT / "configs" / "coles930.yaml").read_text())
RADII = np.array([4.0, 8.0, 12.0, 17.0])
runner = CliRunner()


def _cfg(**changes):
    """The COLES 930 with config changes ``section__key=value``; a value None deletes the key."""
    d = copy.deepcopy(BASE)
    for k, v in changes.items():
        sec, key = k.split("__")
        if v is None:
            d[sec].pop(key, None)
        else:
            d.setdefault(sec, {})[key] = v
    return parse_config(d)


def _dead_masses(model, theta):
    """(m, x, y) of every moving mass but the load, rigid, at boom angle θ: written here from
    the bodies' data (boom cloud, bracket rod, piston, tube, oil column on the line B0–D)."""
    geo, b = model.geometry, model.boom
    A0, B0 = np.asarray(geo.A0), np.asarray(geo.B0)
    u = np.array([math.cos(theta), math.sin(theta)])
    pts = [(m, A0 + s * u) for m, s in zip(b.fe.cloud_m, b.fe.cloud_s)]
    ang = theta + model.bracket_angle_rad
    pts.append((model.bracket.mass_kg, A0 + model.bracket.centroid_m * np.array([math.cos(ang), math.sin(ang)])))
    D = geo.eye_position(np.array([theta]))[0]
    e = (D - B0) / np.linalg.norm(D - B0)
    head = np.linalg.norm(D - B0) - geo.piston_length
    pts.append((model.piston.mass_kg, B0 + (head + model.piston.centroid_m) * e))
    pts.append((model.cylinder.mass_kg, B0 + model.cylinder.centroid_m * e))
    pts.append((model.oil_density * model.oil_area_m2 * head, B0 + head / 2 * e))
    return pts


def test_wind_on_the_load_static_closed_form():
    """Wind on the load only, rigid boom, at rest: the moment balance about the front jack with
    the rope force (W down, F_w = q c A horizontal at the tip) gives W_tip = [F_C C − Σ m g
    (x − x_B)] / [(x_C − x_B) + β (y_C − y_B)], β = F_w / W (area per t) or F_w fixed (area):
    the product's closed form and its root of d'Alembert at rest agree to 1e-6."""
    for area in (dict(wind__load_area_m2_per_t=1.5), dict(wind__load_area_m2_per_t=None,
                                                           wind__load_area_m2=6.0)):
        cfg = _cfg(wind__speed_m_s=13.9, wind__boom_drag_coefficient=0.0, **area)
        model = build_model(cfg, rigid=True)
        w = cfg.wind
        q = 0.5 * w.air_density_kg_m3 * w.speed_m_s ** 2
        xB, yB = model.geometry.jack_front
        for R in RADII:
            th = float(model.geometry.theta_at_radius(R))
            M_dead = sum(m * model.gravity * (r[0] - xB) for m, r in _dead_masses(model, th))
            C = np.asarray(model.geometry.A0) + 19.5 * np.array([math.cos(th), math.sin(th)])
            num = model.chassis_weight_N * model.geometry.arm_chassis_m - M_dead
            if w.load_area_m2_per_t:
                beta = q * w.load_drag_coefficient * w.load_area_m2_per_t / (1000 * model.gravity)
                W = num / ((C[0] - xB) + beta * (C[1] - yB))
            else:
                W = (num - q * w.load_drag_coefficient * w.load_area_m2 * (C[1] - yB)) / (C[0] - xB)
            got = float(static_tipping_load_N(model, th)[0])
            root = float(static_tipping_load_sagged_N(model, th)[0])
            assert got == pytest.approx(W, rel=1e-6)
            assert root == pytest.approx(W, rel=1e-6)
        level = build_model(_cfg(), rigid=True)
        assert (static_tipping_load_N(model, level.geometry.theta_at_radius(RADII))
                < static_tipping_load_N(level, level.geometry.theta_at_radius(RADII))).all()


def test_tilted_stand_static_closed_form():
    """A rigid crane on a stand tilted toward the load by α: every mass (chassis at its height,
    the bodies, the tip) turned by −α about the origin into the world frame, the weights vertical
    there, moments about the turned front jack: W_tip equals the product's closed form and its
    d'Alembert root to 1e-6; tilt 0 gives today's closed form bit for bit."""
    for tilt in (1.0, 5.0):
        cfg = _cfg(ground__tilt_percent=tilt)
        model = build_model(cfg, rigid=True)
        a = math.atan(tilt / 100)
        rot = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])  # by −α

        def world_x(r):
            return (rot @ np.asarray(r, float))[0]

        xB = world_x(model.geometry.jack_front)
        g = model.gravity
        cg = (cfg.points.chassis_cg_x_m, cfg.points.chassis_cg_y_m)
        for R in RADII:
            th = float(model.geometry.theta_at_radius(R))
            M_dead = sum(m * g * (world_x(r) - xB) for m, r in _dead_masses(model, th))
            C = np.asarray(model.geometry.A0) + 19.5 * np.array([math.cos(th), math.sin(th)])
            W = (cfg.chassis.weight_N * (xB - world_x(cg)) - M_dead) / (world_x(C) - xB)
            assert float(static_tipping_load_N(model, th)[0]) == pytest.approx(W, rel=1e-6)
            assert float(static_tipping_load_sagged_N(model, th)[0]) == pytest.approx(W, rel=1e-6)
    level = build_model(_cfg(), rigid=True)
    zero = build_model(_cfg(ground__tilt_percent=0.0, points__chassis_cg_y_m=None), rigid=True)
    th = level.geometry.theta_at_radius(RADII)
    assert np.array_equal(static_tipping_load_N(level, th), static_tipping_load_N(zero, th))


def test_zero_wind_and_tilt_change_nothing_bit_for_bit():
    """The config's wind (speed 0) and ground (tilt 0) sections, and no such sections: the same
    jack reactions of the compiled and the scipy engines, the same full run and static curves,
    bit for bit (the full sweep: docs/load_cases.md §6)."""
    bare = copy.deepcopy(BASE)
    for k in ("wind", "ground", "hoist"):
        bare.pop(k)
    bare["points"].pop("chassis_cg_y_m")
    a, b = build_model(parse_config(bare)), build_model(_cfg())
    cfg = _cfg()
    for engine, rigid in (("compiled", False), ("scipy", True)):
        st = settings_from_config(cfg, motion_time_s=10.0, direction="up", engine=engine)
        ma, mb = (a.as_rigid(), b.as_rigid()) if rigid else (a, b)
        fa = simulate_batch(ma, st, [25.0, 40.0], jack_only=True)[2]
        fb = simulate_batch(mb, st, [25.0, 40.0], jack_only=True)[2]
        assert np.array_equal(fa, fb)
    st = settings_from_config(cfg, motion_time_s=10.0, direction="down", load_kN=30.0)
    ra, rb = simulate(a, st), simulate(b, st)
    for key in ("F_A_N", "F_A_dalembert_N", "piston_force_N", "rope_tension_N", "eta"):
        assert np.array_equal(getattr(ra, key), getattr(rb, key)), key
    th = a.geometry.theta_at_radius(RADII)
    assert np.array_equal(static_tipping_load_sagged_N(a, th), static_tipping_load_sagged_N(b, th))


def test_energy_balance_with_wind_on_a_tilted_stand():
    """Piston + winch + wind work = Δ(kinetic + potential in the tilted gravity + elastic) +
    damping loss (the energies summed over the mass cloud, the wind's power from its forces and
    the points' velocities): the new terms of the equations of motion do the work they should;
    without the wind's work the balance is off by far more."""
    cfg = _cfg(wind__speed_m_s=13.9, ground__tilt_percent=2.0, cylinder__oil_density_kg_m3=0.0)
    r = simulate(build_model(cfg), settings_from_config(
        cfg, motion_time_s=10.0, direction="up", load_kN=32.4, output_step_s=0.002, rtol=1e-7,
        atol=1e-10))
    E = r.energy
    total = E["kinetic"] + E["potential"] + E["elastic"]
    scale = abs(np.trapezoid(E["piston_power"], r.t))
    base = E["piston_power"] + E["winch_power"] - E["damping_power"]
    with_wind = np.abs(total - total[0] - cumulative_trapezoid(base + E["wind_power"], r.t, initial=0)).max()
    without = np.abs(total - total[0] - cumulative_trapezoid(base, r.t, initial=0)).max()
    assert with_wind < 1e-6 * scale  # measured 7e-8
    assert without > 1e-3 * scale  # measured 1.7e-2
    assert np.abs(r.F_A_N - r.F_A_dalembert_N).max() < 1e-6 * 32.4e3


def test_slow_rigid_motion_in_steady_wind_on_a_slope_matches_the_static_curve():
    """T = 300 s up, rigid boom, steady wind (no gust) on a 2 % slope: the exact rigid chart
    equals the static closed form within 0.1 % (measured 3e-4 at 4 m, less farther out)."""
    cfg = _cfg(wind__speed_m_s=13.9, ground__tilt_percent=2.0)
    model = build_model(cfg, rigid=True)
    st = settings_from_config(cfg, motion_time_s=300.0, direction="up", output_step_s=0.05,
                              gust_rise_s=0.0)
    dyn = rigid_tipping_loads_kN(model, st, RADII)
    static = static_tipping_load_N(model, model.geometry.theta_at_radius(RADII)) / 1e3
    np.testing.assert_allclose(dyn, static, rtol=1e-3)


def test_right_hand_sides_agree_with_wind_and_tilt():
    """Bookkeeping (the same equations written five times): the batched and single-load Python
    right-hand sides, the vectorised accelerations, the mass-cloud form of the second-order
    equations and the compiled engine agree at random states in a gust on a slope."""
    from flexcrane_cli.dynamics.compiled import drive_parameters, rhs, sparse_operator, work_size
    from flexcrane_cli.dynamics.equations import Drive, EquationsOfMotion
    from flexcrane_cli.dynamics.simulate import piston_motion

    for theory in ("second_order", "linear"):
        cfg = _cfg(wind__speed_m_s=13.9, ground__tilt_percent=2.0, boom__theory=theory)
        model = build_model(cfg)
        mot, th0, _ = piston_motion(model, settings_from_config(cfg, motion_time_s=10.0))
        drive = Drive(model, mot, th0, 3.0)
        mL = np.array([2500.0, 4000.0])
        n = model.boom.n_modes
        x = np.random.default_rng(1).normal(size=(2, 2 * n + 2)) * np.r_[
            1e-3 * np.ones(n), 0.05, 1e-2 * np.ones(n), 0.02]
        t = 1.3  # inside the gust's rise
        batch = EquationsOfMotion(model, drive, mL)
        ob = batch.rhs(t, x.ravel()).reshape(2, -1)
        qdd, _ = batch.accelerations(np.array([[t, t]]), x[None, :, :n + 1], x[None, :, n + 1:],
                                     load_mass=mL[None])
        np.testing.assert_allclose(qdd[0], ob[:, n + 1:], rtol=1e-12, atol=1e-12 * np.abs(ob).max())
        op = batch.polynomial_operator()
        ptr, col, val, row, ia, ib, ic = sparse_operator(op)
        for j in range(2):
            single = EquationsOfMotion(model, drive, mL[j]).rhs(t, x[j])
            out = np.empty(2 * n + 2)
            rhs(t, x[j].copy(), out, drive_parameters(drive), ptr, col, val, row, ia, ib, ic,
                np.ascontiguousarray(model.boom.phi_tip), n, model.gravity, mL[j],
                np.empty(work_size(op, n)))
            scale = np.abs(single).max()
            assert np.abs(single - ob[j]).max() < 1e-12 * scale
            assert np.abs(out - single).max() < 1e-12 * scale


def test_gust_from_still_air():
    """The gust's pressure: 0 at t = 0, ((1 − cos(π t/T_g))/2)² while rising, the full q after
    T_g (docs/load_cases.md §1); the Python and compiled forms agree (bookkeeping)."""
    from flexcrane_cli.dynamics.compiled import wind_factor
    from flexcrane_cli.model.load_cases import GUST_RISE_S, gust_factor

    t = np.array([0.0, 0.75, 1.5, 2.25, 3.0, 10.0])
    expect = (0.5 * (1 - np.cos(np.pi * np.minimum(t, GUST_RISE_S) / GUST_RISE_S))) ** 2
    np.testing.assert_allclose(gust_factor(t, GUST_RISE_S), expect, atol=1e-15)
    assert gust_factor(1.5, GUST_RISE_S) == pytest.approx(0.25)
    assert [wind_factor(v, GUST_RISE_S) for v in t] == pytest.approx(list(expect), abs=1e-15)
    assert gust_factor(0.2, 0.0) == 1.0 and wind_factor(0.2, 0.0) == 1.0


def test_config_errors_name_the_key():
    with pytest.raises(ConfigError, match=r"^wind.load_area_m2_per_t: missing: give either"):
        _cfg(wind__load_area_m2_per_t=None)
    with pytest.raises(ConfigError, match=r"^points.chassis_cg_y_m: missing: needed with "
                                          r"ground.tilt_percent = 1"):
        _cfg(ground__tilt_percent=1.0, points__chassis_cg_y_m=None)
    with pytest.raises(ConfigError, match=r"^ground.tilt_percent: -1: must be >= 0"):
        _cfg(ground__tilt_percent=-1.0)
    with pytest.raises(ConfigError, match=r"^wind.speed_m_s: 99: outside the plausible range"):
        _cfg(wind__speed_m_s=99.0)
    with pytest.raises(ConfigError, match=r"^hoist.parts_of_line: 2.5: expected a whole number"):
        _cfg(hoist__parts_of_line=2.5)


def test_sweep_per_wind_speed(tmp_path):
    """`sweep --wind 0,13.9`: one chart per speed in a family, its summary with the envelope over
    the speeds; the 0 m/s member's chart is byte for byte the plain sweep's (speed 0 changes
    nothing); the 13.9 m/s chart names its load case in the rating basis and is lower."""
    import pandas as pd

    small = ["--rigid", "--times", "10", "--directions", "up", "--radii", "17", "--jobs", "1",
             "--quiet"]
    cfg = str(ROOT / "configs" / "coles930.yaml")
    res = runner.invoke(app, ["sweep", cfg, *small, "--wind", "0,13.9", "--out", str(tmp_path / "w")])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["sweep", cfg, *small, "--out", str(tmp_path / "plain")])
    assert res.exit_code == 0, res.output
    fam = tmp_path / "w" / "coles930-wind"
    for name in ("load_chart.csv", "rated_chart.csv"):
        assert ((fam / "wind_speed_m_s-0" / name).read_bytes()
                == (tmp_path / "plain" / "coles930" / name).read_bytes())
    windy = pd.read_csv(fam / "wind_speed_m_s-13.9" / "load_chart.csv")
    assert windy.rating_basis.str.contains("in-service wind 13.9 m/s").all()
    table = pd.read_csv(fam / "family_rated_t.csv")
    assert np.array_equal(table.all_wind_speeds, table[["wind_speed_m_s-0", "wind_speed_m_s-13.9"]].min(axis=1))
    assert (table["wind_speed_m_s-13.9"] <= table["wind_speed_m_s-0"]).all()
    res = runner.invoke(app, ["sweep", cfg, *small, "--wind", "0,-3"])
    assert res.exit_code == 2 and "error: --wind: '0,-3': expected" in res.output


def test_slewing_sector_statics_on_a_slope_and_in_wind():
    """The static sector curve (3-D edge moments: cos α on the weights, −sin α (n·d̂) g Σ m h
    for the slope, the wind's moment at its height) at slew angle 0 is the planar static curve
    of the tilted crane (2 % toward the load) and of the crane in wind, two formulations, to
    1e-9; a slope falling to the left (90°) lowers the 360° sector's tipping load; --slew on a
    slope is refused with one line naming ground.tilt_percent."""
    from flexcrane_cli.charts import slewing as sl

    for changes in (dict(ground__tilt_percent=2.0), dict(wind__speed_m_s=13.9)):
        cfg = _cfg(**changes)
        model = build_model(cfg, rigid=True)
        fp = sl.footprint_from_config(cfg)
        th = model.geometry.theta_at_radius(RADII)
        s0 = sl.static_sector_tipping_kN(model, fp, sl.Sector("0", 0.0, 0.0), th)
        np.testing.assert_allclose(s0, static_tipping_load_N(model, th) / 1e3, rtol=1e-9)
    level = build_model(_cfg(), rigid=True)
    left = build_model(_cfg(ground__tilt_percent=2.0, ground__tilt_direction_deg=90.0), rigid=True)
    fp = sl.footprint_from_config(_cfg())
    full = sl.standard_sectors(fp)["360"]
    th = level.geometry.theta_at_radius(RADII)
    assert (sl.static_sector_tipping_kN(left, fp, full, th)
            < sl.static_sector_tipping_kN(level, fp, full, th)).all()
    d = copy.deepcopy(BASE)
    d["ground"]["tilt_percent"] = 1.0
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "c.yaml"
        p.write_text(yaml.safe_dump(d))
        res = runner.invoke(app, ["sweep", str(p), "--slew", "front", "--rigid", "--quiet",
                                  "--out", str(Path(tmp) / "o")])
    assert res.exit_code == 2 and "ground.tilt_percent: 1: --slew charts a level stand" in res.output
