"""Lifting the load off the ground (docs/load_cases.md §3): the rigid boom's closed form, the
flexible boom's tip in series with the rope, a second integrator, the time-step convergence of
φ and of the lift-off chart, F_A by eq. (21) and d'Alembert, EN 13001-2's φ2 and the command."""
from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from scipy.optimize import fsolve
from typer.testing import CliRunner

from flexcrane_cli.charts.lift_off_chart import en13001_phi2, lift_off_tipping_loads
from flexcrane_cli.cli import app
from flexcrane_cli.config.reading import parse_config
from flexcrane_cli.dynamics.lift_off import (Hoist, LiftOffEquations, lift_off_batch,
                                             simulate_lift_off, tip_compliance_m_N)
from flexcrane_cli.model.crane import build_model

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


@pytest.fixture(scope="module")
def hoist(cfg):
    return Hoist.from_config(cfg)


def test_rigid_boom_peak_is_the_closed_form(model, hoist):
    """Rigid boom, undamped rope: T rises as k v_h t until T = W, then the load oscillates on
    the rope, T_max = W (1 + v_h ω / g), ω = √(k g / W): within 0.5 % (measured 1e-5) over
    radii and loads, and the load leaves the ground at t = W / (k v_h)."""
    rigid = model.as_rigid()
    R = np.array([4.0, 8.0, 12.0, 17.0, 6.0, 14.0])
    W = np.array([20.0, 20.0, 50.0, 50.0, 100.0, 8.0])
    for r in lift_off_batch(rigid, R, W, hoist, forces=False):
        k, w_N = r.rope_stiffness_N_m, r.load_kN * 1e3
        omega = math.sqrt(k * 9.81 / w_N)
        assert r.dynamic_factor == pytest.approx(1 + hoist.hook_speed_m_s * omega / 9.81, rel=5e-3)
        assert r.dynamic_factor == pytest.approx(1 + hoist.hook_speed_m_s * omega / 9.81, rel=1e-4)
        assert r.lift_time_s == pytest.approx(w_N / (k * hoist.hook_speed_m_s), rel=1e-6)
        assert k == pytest.approx(4 * 1.2e7 / r.hanging_length_m)


def test_tip_in_series_with_the_rope(cfg, hoist):
    """The load held on the ground, the hook raised by Δ: the equations' static state (η̈ = 0,
    solved here) carries T = k_eff Δ, k_eff = (1/k + c_tip)⁻¹ with the tip's compliance along
    gravity c_tip = Ŷ¹ᵀ Φ_C K⁻¹ Φ_Cᵀ Ŷ¹ (linear boom: exact; the closed form uses K and Φ_C
    only, the equations the polynomial operator, the tip's height and the rope's pull)."""
    d = yaml.safe_load((ROOT / "configs" / "coles930.yaml").read_text())
    d["boom"]["theory"] = "linear"
    model = build_model(parse_config(d))
    n = model.boom.n_modes
    for R in (6.0, 12.0, 17.0):
        eq = LiftOffEquations(model, float(model.geometry.theta_at_radius(R)), 500.0, hoist)
        t = 0.02  # hook raised by Δ = v_h t; the load (500 kN) stays on the ground
        eta = fsolve(lambda e: eq.rhs(t, np.r_[e, 0.0, np.zeros(n + 1)])[n + 1:2 * n + 1],
                     eq.eta0, xtol=1e-13)
        T = eq.tension(t, np.r_[eta, 0.0, np.zeros(n + 1)])
        k_eff = 1 / (1 / eq.stiffness() + tip_compliance_m_N(model, eq.theta))
        assert T == pytest.approx(k_eff * hoist.hook_speed_m_s * t, rel=1e-8)


def test_flexible_boom_between_the_closed_forms(model, hoist):
    """Flexible boom at three radii: φ lies between the quasi-static series spring's closed form
    (the boom tip's compliance in series with the rope, its mass neglected) and the rigid boom's
    (the rope alone): the boom is far softer than the rope (k_tip 0.26-0.96 MN/m against
    2.5-6.8 MN/m), which lowers φ, and its mass, set moving as the rope takes the load, lifts φ
    above the quasi-static value (docs/load_cases.md §3)."""
    R = np.array([6.0, 12.0, 17.0])
    for r in lift_off_batch(model, R, np.full(3, 20.0), hoist, forces=False):
        W = r.load_kN * 1e3
        k = r.rope_stiffness_N_m
        k_eff = 1 / (1 / k + tip_compliance_m_N(model, r.theta_rad))
        series = 1 + hoist.hook_speed_m_s * math.sqrt(k_eff * 9.81 / W) / 9.81
        rigid = 1 + hoist.hook_speed_m_s * math.sqrt(k * 9.81 / W) / 9.81
        assert series < r.dynamic_factor < rigid


def test_second_integrator_agrees(model, hoist):
    """The product's fixed-step RK4 (events split inside a step) and scipy's adaptive Radau with
    exact event location (tests/references/lift_off_radau.py) on the same equations: φ within
    1e-3 (measured 5e-5) and the lift-off time within 1e-4 s."""
    from tests.references.lift_off_radau import radau_lift_off

    r = lift_off_batch(model, [4.0], [20.0], hoist, forces=False)[0]
    phi, lift = radau_lift_off(model, 4.0, 20.0, hoist, rtol=1e-6, atol=1e-9)
    assert r.dynamic_factor == pytest.approx(phi, rel=1e-3)
    assert r.lift_time_s == pytest.approx(lift, abs=1e-4)


def test_time_step_convergence(model, hoist):
    """φ and the lift-off chart at the default step and at half of it: φ within 5e-4 (flexible,
    R = 17 m, where the load touches down again after lifting: measured 4e-5; where it does not,
    1e-6; at twice the default step this case is off by 3e-3), the chart within its tolerance
    (rigid boom)."""
    a = lift_off_batch(model, [17.0], [20.0], hoist, forces=False)[0]
    b = lift_off_batch(model, [17.0], [20.0], hoist, forces=False, step_scale=0.5)[0]
    assert a.warnings and "touches the ground again" in a.warnings[0]
    assert a.dynamic_factor == pytest.approx(b.dynamic_factor, rel=5e-4)
    rigid = model.as_rigid()
    tol = 0.2
    one = lift_off_tipping_loads(rigid, [14.0], hoist, tol)
    half = lift_off_tipping_loads(rigid, [14.0], hoist, tol, step_scale=0.5)
    for p, q in zip(one, half):
        assert p["hi_kN"] - p["lo_kN"] <= tol * (1 + 1e-9)
        assert 0.5 * (p["lo_kN"] + p["hi_kN"]) == pytest.approx(0.5 * (q["lo_kN"] + q["hi_kN"]), abs=tol)


def test_jack_reaction_two_ways_and_the_bracket(model, hoist):
    """During a flexible lift-off F_A by eq. (21) (joint forces of the boom and the cylinder) and
    by d'Alembert about the tipping edge agree to 1e-6 of W; the rigid lift-off chart's bracket
    holds a load that stays and one that tips."""
    r = simulate_lift_off(model, 12.0, 30.0, hoist)
    assert np.abs(r.F_A_N - r.F_A_dalembert_N).max() < 1e-6 * 30e3
    # the minimum is refined between the steps (a parabola through the lowest three)
    assert r.min_F_A_N <= float(r.F_A_dalembert_N.min()) + 1e-6
    assert r.min_F_A_N == pytest.approx(float(r.F_A_dalembert_N.min()), rel=5e-3)
    rigid = model.as_rigid()
    p = lift_off_tipping_loads(rigid, [12.0], hoist, 0.2)[0]
    lo, hi = lift_off_batch(rigid, [12.0, 12.0], [p["lo_kN"], p["hi_kN"]], hoist)
    assert lo.min_F_A_N > 0 >= hi.min_F_A_N


def test_en13001_phi2_table():
    """Bookkeeping: EN 13001-2 Table 2, φ2 = φ2,min + β2 v_h (HC1 1.05 + 0.17 v_h ... HC4 1.20 +
    0.68 v_h)."""
    assert en13001_phi2(0.5) == pytest.approx(dict(HC1=1.135, HC2=1.27, HC3=1.405, HC4=1.54))


def test_simulate_lift_off_command(tmp_path):
    """`simulate --motion lift_off --radius R --rigid`: history, lift-off chart and φ table, φ
    the closed form; without a hoist section or with a radius outside the range: one line, exit 2."""
    d = yaml.safe_load((ROOT / "configs" / "coles930.yaml").read_text())
    d["chart"]["radii_m"] = [8, 16]
    cfgp = tmp_path / "c.yaml"
    cfgp.write_text(yaml.safe_dump(d))
    out = tmp_path / "o"
    res = runner.invoke(app, ["simulate", str(cfgp), "--motion", "lift_off", "--radius", "12",
                              "--load", "20", "--rigid", "--out", str(out), "--no-plots"])
    assert res.exit_code == 0, res.output
    h = pd.read_csv(out / "history.csv")
    chart = pd.read_csv(out / "lift_off_chart.csv")
    phi = pd.read_csv(out / "phi_table.csv")
    assert list(chart.radius_m) == [8, 16] and (chart.lift_off_tipping_load_kN
                                                < chart.static_tipping_load_kN).all()
    np.testing.assert_allclose(phi.phi, phi.phi_rigid_boom, rtol=1e-3)
    k = float(phi.rope_stiffness_N_m[phi.radius_m == 16].iloc[0])
    assert h.rope_force_N.max() > 20e3 * (1 + 0.5 * math.sqrt(k * 9.81 / 20e3) / 9.81) * 0.5
    assert "phi = " in res.output
    bare = copy.deepcopy(d)
    bare.pop("hoist")
    (tmp_path / "b.yaml").write_text(yaml.safe_dump(bare))
    res = runner.invoke(app, ["simulate", str(tmp_path / "b.yaml"), "--motion", "lift_off",
                              "--radius", "12", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and "error: --motion: 'lift_off': needs the config's hoist" in res.output
    res = runner.invoke(app, ["simulate", str(cfgp), "--motion", "lift_off", "--radius", "30",
                              "--out", str(tmp_path / "y")])
    assert res.exit_code == 2 and "error: --radius: 30.0: --motion lift_off needs" in res.output
