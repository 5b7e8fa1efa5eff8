"""Slewing sectors: eq. (21) generalised to every edge of the footprint (flexcrane_cli/slewing.py)."""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from hypothesis import given, settings, strategies as st
from typer.testing import CliRunner

from flexcrane_cli.charts import slewing as sl
from flexcrane_cli.cli import app
from flexcrane_cli.charts.sectors import rigid_sector_tipping_kN, slew_axis_loads
from flexcrane_cli.dynamics.simulate import settings_from_config, simulate_batch
from flexcrane_cli.charts.tipping import rigid_tipping_loads_kN

REPO = Path(__file__).resolve().parents[1]
runner = CliRunner()


@pytest.fixture(scope="module")
def fp(cfg):
    return sl.footprint_from_config(cfg)


@pytest.fixture(scope="module")
def flexible_runs(cfg, model):
    """Full post-processing (Newton–Euler joint forces, eq. 21) and the fast path's V, M_S."""
    st_ = settings_from_config(cfg, motion_time_s=10.0, direction="up")
    loads = [40.0, 70.0]
    return simulate_batch(model, st_, loads), slew_axis_loads(model, st_, loads)


def test_psi0_front_edge_is_eq21(flexible_runs, fp):
    """ψ = 0, front edge: M_e / a_e is the planar F_A of eq. (21), from another formulation
    (fast-path d'Alembert moments about the slew axis vs Newton–Euler joint forces)."""
    full, (theta, V, M) = flexible_runs
    for j, res in enumerate(full):
        np.testing.assert_allclose(theta, res.theta)
        front = sl.edge_reactions_N(fp, V[j], M[j], 0.0)[0]
        assert np.abs(front - res.F_A_N).max() < 1e-9 * np.abs(res.F_A_N).max()


def test_slew_axis_loads_match_joint_forces(flexible_runs, model):
    """V and M_S from the invariant mass integrals vs F_A0 + F_B0 of the joint multipliers."""
    full, (theta, V, M) = flexible_runs
    geo = model.geometry
    S = np.array([geo.slew_axis_x, geo.jack_front[1]])
    for j, res in enumerate(full):
        F = res.F_A0_N + res.F_B0_N
        np.testing.assert_allclose(V[j], F[:, 1], rtol=1e-10, atol=1e-6)
        A0, B0 = np.asarray(geo.A0) - S, np.asarray(geo.B0) - S
        Ms = (A0[0] * res.F_A0_N[:, 1] - A0[1] * res.F_A0_N[:, 0]
              + B0[0] * res.F_B0_N[:, 1] - B0[1] * res.F_B0_N[:, 0])
        np.testing.assert_allclose(M[j], Ms, rtol=1e-10, atol=1e-4)


def test_psi0_rigid_chart_equals_planar_chart(cfg, model, fp):
    st_ = settings_from_config(cfg, motion_time_s=10.0, direction="down")
    radii = np.array([5.0, 9.0, 13.0, 17.0])
    planar = rigid_tipping_loads_kN(model, st_, radii)
    sector = rigid_sector_tipping_kN(model, fp, st_, [sl.Sector("0", 0.0, 0.0)], radii)[0]
    np.testing.assert_allclose(sector, planar, rtol=1e-9)


def _hand_side_edge_tipping_kN(cfg, model, psi, R):
    """Closed form, crane at rest, rigid boom, left edge y = w (normal +y): every weight at
    its plan position; the load W at lateral y = R sin ψ tips it when
    W (R sin ψ − w) = W_car (w − y_car) + Σ W_i (w − (x_i − x_S) sin ψ)."""
    f, geo, g = cfg.footprint, model.geometry, model.gravity
    w = f.jack_front_left_m[1]
    xS = cfg.points.slew_axis_x_m
    th = float(geo.theta_at_radius(R))
    b = model.boom
    weights = [(b.mass_kg * g, geo.A0[0] + b.first_moment_kg_m / b.mass_kg * math.cos(th))]
    ang = th + model.bracket_angle_rad
    weights.append((model.bracket.mass_kg * g, geo.A0[0] + model.bracket.centroid_m * math.cos(ang)))
    D = geo.eye_position(th)
    s = math.hypot(D[0] - geo.B0[0], D[1] - geo.B0[1])
    ex = (D[0] - geo.B0[0]) / s
    head = s - geo.piston_length
    weights += [(model.piston.mass_kg * g, geo.B0[0] + (head + model.piston.centroid_m) * ex),
                (model.cylinder.mass_kg * g, geo.B0[0] + model.cylinder.centroid_m * ex),
                (model.oil_density * model.oil_area_m2 * head * g, geo.B0[0] + head / 2 * ex),
                (f.superstructure_weight_N, f.superstructure_cg_x_m)]
    w_car = cfg.chassis.weight_N - f.superstructure_weight_N
    stab = w_car * (w - f.carrier_cg_y_m) + sum(W * (w - (x - xS) * math.sin(psi)) for W, x in weights)
    return stab / (R * math.sin(psi) - w) / 1000.0


@pytest.mark.parametrize("psi_deg", [60.0, 90.0])
def test_static_side_edge_closed_form(cfg, model, fp, psi_deg):
    psi = math.radians(psi_deg)
    radii = np.array([6.0, 10.0, 14.0])
    tool = sl.static_sector_tipping_kN(model, fp, sl.Sector("a", psi, psi), geo_theta(model, radii))
    hand = [_hand_side_edge_tipping_kN(cfg, model, psi, R) for R in radii]
    np.testing.assert_allclose(tool, hand, rtol=1e-9)  # two forms of the same closed form


def geo_theta(model, radii):
    return model.geometry.theta_at_radius(np.asarray(radii, float))


def test_slow_rigid_motion_reproduces_side_closed_form(cfg, model, fp):
    """The whole dynamic chain (simulation, moments about the slew axis, edge lines, root) at
    T = 300 s up vs the hand-computed static tipping load about the side edge, ψ = 60°."""
    psi = math.radians(60.0)
    st_ = settings_from_config(cfg, motion_time_s=300.0, direction="up", output_step_s=0.05)
    radii = np.array([8.0, 14.0])
    dyn = rigid_sector_tipping_kN(model, fp, st_, [sl.Sector("60", psi, psi)], radii)[0]
    hand = np.array([_hand_side_edge_tipping_kN(cfg, model, psi, R) for R in radii])
    np.testing.assert_allclose(dyn, hand, rtol=1e-3)


def _symmetric_footprint(fp, half_length=2.75, half_width=2.0, car_dx=-0.4):
    xS, yS = fp.slew_axis_xy_m
    j = np.array([[xS + half_length, yS - half_width], [xS + half_length, yS + half_width],
                  [xS - half_length, yS + half_width], [xS - half_length, yS - half_width]])
    return replace(fp, jacks_xy_m=j, carrier_cg_xy_m=np.array([xS + car_dx, yS]))


def test_mirrored_footprint_swaps_front_and_rear(cfg, model, fp):
    st_ = settings_from_config(cfg, motion_time_s=10.0, direction="up")
    radii = np.array([6.0, 12.0])
    sym = _symmetric_footprint(fp)
    mir = sl.mirrored(sym)

    def front_rear(f):
        secs = sl.standard_sectors(f)
        return rigid_sector_tipping_kN(model, f, st_, [secs["front"], secs["rear"]], radii)

    a, b = front_rear(sym), front_rear(mir)
    assert np.all(np.abs(a[0] / a[1] - 1) > 0.02)  # the carrier's offset makes them differ
    np.testing.assert_allclose(b[0], a[1], rtol=1e-9)
    np.testing.assert_allclose(b[1], a[0], rtol=1e-9)
    centred = rigid_sector_tipping_kN(model, _symmetric_footprint(fp, car_dx=0.0), st_,
                                      [sl.standard_sectors(sym)["front"], sl.standard_sectors(sym)["rear"]],
                                      radii)
    np.testing.assert_allclose(centred[0], centred[1], rtol=1e-9)


@st.composite
def footprints(draw):
    """Convex quadrilaterals around the slew axis: one jack per quadrant."""
    base = [-45.0, 45.0, 135.0, 225.0]
    pts = []
    for b in base:
        a = math.radians(b + draw(st.floats(-30, 30)))
        r = draw(st.floats(1.5, 4.0))
        pts.append([1.83 + r * math.cos(a), r * math.sin(a)])
    pts = np.array(pts)
    v = np.roll(pts, -1, 0) - pts
    turn = v[:, 0] * np.roll(v, -1, 0)[:, 1] - v[:, 1] * np.roll(v, -1, 0)[:, 0]
    if not np.all(turn > 1e-3):
        from hypothesis import reject
        reject()
    return pts


@settings(max_examples=25, deadline=None)
@given(jacks=footprints(), lo=st.floats(-200, 200), width=st.floats(0, 120),
       car=st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3)))
def test_360_never_exceeds_a_sector(cfg, model, fp, jacks, lo, width, car):
    f = replace(fp, jacks_xy_m=jacks, carrier_cg_xy_m=fp.slew_axis_xy_m + np.array(car))
    theta = geo_theta(model, [5.0, 9.0, 15.0])
    full = sl.static_sector_tipping_kN(model, f, sl.standard_sectors(f)["360"], theta)
    sector = sl.Sector("s", math.radians(lo), math.radians(lo + width))
    part = sl.static_sector_tipping_kN(model, f, sector, theta)
    assert np.all(full <= part * (1 + 1e-12))
    # and the closed-form sector minimum vs a dense sampling of the slew angles
    psis = np.linspace(sector.lo_rad, sector.hi_rad, 721)
    V = np.array([-3e5, -2e5])
    M = np.array([-9e5, 4e5])
    sampled = np.min([sl.edge_reactions_N(f, V, M, p).min(0) for p in psis], axis=0)
    exact = sl.sector_reaction_N(f, V, M, sector)
    lever = sl.support_edges(f.jacks_xy_m).lever_m.min()
    rounding = 1e-9 * 1e6
    assert np.all(exact <= sampled + rounding)
    assert np.all(sampled - exact <= np.abs(M).max() / lever * (psis[1] - psis[0]) ** 2 + rounding)


def test_sweep_slew_sectors(tmp_path):
    """--slew through the CLI (rigid, small): ψ = 0 is the planar chart; 360 ≤ every sector."""
    res = runner.invoke(app, ["sweep", "configs/coles930.yaml", "--times", "10", "--directions",
                              "up", "--radii", "6,12", "--rigid", "--jobs", "1", "--quiet",
                              "--slew", "0,front,rear,360", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    df = pd.read_csv(tmp_path / "coles930" / "sector_chart.csv")
    planar = pd.read_csv(tmp_path / "coles930" / "load_chart.csv")
    paper = planar[(planar.curve == "static") | (planar.motion == "full")]  # the sectors' motions
    paper = pd.concat([paper, paper.groupby("radius_m", as_index=False).tipping_load_kN.min()
                       .assign(curve="envelope")])
    for curve in ("static", "dynamic", "envelope"):
        at0 = df[(df.sector == "0deg") & (df.curve == curve)].tipping_load_kN.to_numpy()
        ref = paper[paper.curve == curve].tipping_load_kN.to_numpy()
        np.testing.assert_allclose(at0, ref, rtol=1e-5)
        full = df[(df.sector == "360") & (df.curve == curve)].tipping_load_kN.to_numpy()
        for s in ("front", "rear"):
            assert np.all(full <= df[(df.sector == s) & (df.curve == curve)].tipping_load_kN.to_numpy())
    assert (tmp_path / "coles930" / "sector_chart.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, text", [(["--slew", "sideways"], "--slew"),
                                        (["--slew", "60:30"], "--slew")])
def test_bad_slew_option(tmp_path, args, text):
    res = runner.invoke(app, ["sweep", "configs/coles930.yaml", *args, "--out", str(tmp_path)])
    assert res.exit_code == 2 and text in res.output and "Traceback" not in res.output


def test_slew_needs_footprint(tmp_path):
    data = yaml.safe_load((REPO / "configs/coles930.yaml").read_text())
    del data["footprint"]
    data.pop("pads", None)  # the pads need the jacks in plan
    p = tmp_path / "planar.yaml"
    p.write_text(yaml.safe_dump(data))
    res = runner.invoke(app, ["sweep", str(p), "--slew", "front", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "footprint" in res.output and "--slew" in res.output


@pytest.mark.parametrize("key, value, text", [
    ("jack_front_left_m", [4.6, -2.5], "footprint.jack_front_left_m"),
    ("superstructure_weight_N", 3e5, "footprint.superstructure_weight_N"),
    ("slew_axis_y_m", 5.0, "footprint.slew_axis_y_m"),
])
def test_bad_footprint_names_key(tmp_path, key, value, text):
    data = yaml.safe_load((REPO / "configs/coles930.yaml").read_text())
    data["footprint"][key] = value
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(data))
    res = runner.invoke(app, ["validate", str(p)])
    assert res.exit_code == 2 and text in res.output and "Traceback" not in res.output


def test_flexible_sector_search_psi0_is_planar_search(cfg):
    """The flexible search through the sector reactions (g_of_loads): ψ = 0 lands on the
    planar flexible chart within the tolerance, and 360° is never above ψ = 0."""
    from flexcrane_cli.charts.chart import run_task, with_overrides
    from flexcrane_cli.charts.plan import BuiltCrane, curve_tasks
    from flexcrane_cli.charts.sectors import run_sector_task, sector_tasks

    c = BuiltCrane.build(with_overrides(cfg, times_s=[10.0], directions=["up"], radii_m=[12.0],
                                        tolerance_kN=0.5))
    planar = run_task(curve_tasks(c)[0])["rows"][0]
    rows = {r["sector"]: r for r in run_sector_task(sector_tasks(c, "0,360")[0])["rows"]}
    assert abs(rows["0deg"]["tipping_load_kN"] - planar["tipping_load_kN"]) <= 0.5
    assert rows["0deg"]["bracket_kN"] <= 0.5 + 1e-9
    assert rows["360"]["tipping_load_kN"] <= rows["0deg"]["tipping_load_kN"]


def test_chassis_moments_survive_batch_splitting(cfg, model, monkeypatch):
    """Bounded-memory batches (simulate.MAX_BATCH_STATE_VALUES) give the same V, M_S."""
    import flexcrane_cli.dynamics.simulate as sim

    rigid = model.as_rigid()
    st_ = settings_from_config(cfg, motion_time_s=10.0, direction="up")
    whole = slew_axis_loads(rigid, st_, [20.0, 40.0])
    monkeypatch.setattr(sim, "MAX_BATCH_STATE_VALUES", 1)
    split = slew_axis_loads(rigid, st_, [20.0, 40.0])
    for a, b in zip(whole, split):
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-3)
