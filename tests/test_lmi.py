"""LMI table: piston force at rest against an independent static virtual-work balance."""
from __future__ import annotations

import math

import numpy as np
import pytest

from flexcrane_cli.charts.lmi import BAR, lmi_table, piston_area_m2, piston_force_at_rest_N
from flexcrane_cli.charts.tipping import static_tipping_load_N


def _virtual_work_piston_force_N(m, theta, load_N):
    """F = dV/ds at rest: V = weights of the boom cloud, bracket, piston, cylinder tube and the
    load (hanging from the tip, so its height moves with y_C); the oil column's weight works
    through the tube's rotation β (it grows from B0 along the tube). Central differences in θ."""
    geo, g = m.geometry, m.gravity

    def potential(th):
        b = m.boom
        V = g * (b.fe.cloud_m * (geo.A0[1] + b.fe.cloud_s * np.sin(th))).sum()
        V += g * m.bracket.mass_kg * (geo.A0[1] + m.bracket.centroid_m * np.sin(th + m.bracket_angle_rad))
        D = geo.eye_position(th)
        s = np.linalg.norm(D - np.asarray(geo.B0))
        e = (D - np.asarray(geo.B0)) / s
        V += g * m.piston.mass_kg * (geo.B0[1] + (s - geo.piston_length + m.piston.centroid_m) * e[1])
        V += g * m.cylinder.mass_kg * (geo.B0[1] + m.cylinder.centroid_m * e[1])
        V += load_N * (geo.A0[1] + geo.tip_station * np.sin(th))
        return V

    h = 1e-6
    dV = (potential(theta + h) - potential(theta - h)) / (2 * h)
    ds = (geo.stroke_m(theta + h) - geo.stroke_m(theta - h)) / (2 * h)

    def beta(th):
        d = geo.eye_position(th) - np.asarray(geo.B0)
        return math.atan2(d[1], d[0])

    dbeta = (beta(theta + h) - beta(theta - h)) / (2 * h)
    D = geo.eye_position(theta)
    s = np.linalg.norm(D - np.asarray(geo.B0))
    ex = (D - np.asarray(geo.B0))[0] / s
    head = s - geo.piston_length
    m_oil = m.oil_density * m.oil_area_m2 * head
    dV_oil = m_oil * g * (head / 2) * ex * dbeta
    return (dV + dV_oil) / ds


@pytest.mark.parametrize("radius_m", [5.0, 11.0, 17.0])
def test_piston_force_at_rest_equals_virtual_work(cfg, model, radius_m):
    """Rigid boom held at θ_R: the engine's joint multiplier vs the virtual-work balance."""
    rigid = model.as_rigid()
    th = float(rigid.geometry.theta_at_radius(radius_m))
    loads = [30.0, float(static_tipping_load_N(rigid, th)[0] / 1e3)]
    F = piston_force_at_rest_N(rigid, cfg, th, loads)
    for w, f in zip(loads, F):
        ref = _virtual_work_piston_force_N(rigid, th, w * 1e3)
        assert f == pytest.approx(ref, rel=1e-6)  # required 0.1 %; measured ~2e-10


def test_flexible_boom_at_rest_close_to_rigid(cfg, model):
    """The deflected boom shifts its masses and the tip by millimetres: within 1 % of rigid."""
    th = float(model.geometry.theta_at_radius(10.0))
    f_flex = piston_force_at_rest_N(model, cfg, th, [50.0])[0]
    f_rig = piston_force_at_rest_N(model.as_rigid(), cfg, th, [50.0])[0]
    assert f_flex == pytest.approx(f_rig, rel=1e-2)
    assert f_flex != f_rig


def test_table_pressures_and_dynamic_peaks(cfg, model):
    """Pressure = force / bore area; dynamic min ≤ reading at θ_R ≤ max; the dynamic band
    brackets the rest reading of the same load (the motion swings around it)."""
    rigid = model.as_rigid()
    radii = [8.0, 14.0]
    cfg2 = cfg.model_copy(update={"motion": cfg.motion.model_copy(update={"times_s": [10.0],
                                                                          "directions": ["up"]})})
    df = lmi_table(rigid, cfg2, radii, [40.0, 25.0], [130.0, 55.0])
    A = piston_area_m2(cfg)
    assert A == pytest.approx(math.pi * 0.23 ** 2 / 4)
    assert np.allclose(df.pressure_bar, df.piston_force_kN * 1e3 / A / BAR)
    dyn = df[df.motion == "full"]
    assert len(dyn) == 2 and len(df[df.motion == "rest"]) == 4
    assert (dyn.pressure_min_bar <= dyn.pressure_bar).all()
    assert (dyn.pressure_bar <= dyn.pressure_max_bar).all()
    rest = df[df.case == "rest, rated load"].set_index("radius_m").pressure_bar
    for _, r in dyn.iterrows():  # start-up and braking swing the reading both ways
        assert r.pressure_min_bar < rest[r.radius_m] < r.pressure_max_bar
        assert r.excursion_min_percent_at_angle < 0 < r.excursion_max_percent_at_angle
        # the band columns are reproduced from the row itself (docs/lmi.md, Columns)
        assert r.rest_pressure_bar == pytest.approx(rest[r.radius_m], rel=1e-3)
        assert r.band_min_percent == pytest.approx(100 * (r.pressure_min_bar / r.rest_pressure_bar - 1), abs=1e-9)
        assert r.band_max_percent == pytest.approx(100 * (r.pressure_max_bar / r.rest_pressure_bar - 1), abs=1e-9)
        assert r.band_min_percent < 0 < r.band_max_percent


def test_rest_curve_interpolation(cfg, model):
    """The calibration grid (31 angles) interpolates the rest force within 0.1 % between nodes."""
    from flexcrane_cli.charts.lmi import rest_pressure_curve_N

    rigid = model.as_rigid()
    grid, F = rest_pressure_curve_N(rigid, cfg, [30.0, 80.0])
    mid = 0.5 * (grid[10] + grid[11])
    direct = piston_force_at_rest_N(rigid, cfg, mid, [30.0, 80.0])
    for i in range(2):
        assert np.interp(mid, grid, F[i]) == pytest.approx(direct[i], rel=1e-3)
