"""Quasi-static deflection (the trend removed in tip_response.png) and the history table."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from flexcrane_cli.dynamics.response import history_columns, quasi_static_deflection_m


def _residual_m(run, model, T):
    r = run(T, "up")
    qs = quasi_static_deflection_m(model, r.theta, r.settings.load_kN)
    mid = (r.t > 0.2 * T) & (r.t < 0.8 * T)  # away from the start and stop ramps
    return np.abs(r.node_deflection_m[mid, -1] - qs[mid, -1]).max(), np.abs(qs[:, -1]).max()


def test_slow_motion_converges_to_the_quasi_static_deflection(run, model):
    """Independent check (dynamic integration vs a static solve): the slower the motion, the
    closer the tip follows the boom at rest at the same angle; the residual is the vibration
    and inertia the figure analyses. Measured: 0.75 mm at 30 s, 0.03 mm at 120 s of ~147 mm."""
    r30, peak = _residual_m(run, model, 30.0)
    r120, _ = _residual_m(run, model, 120.0)
    assert peak == pytest.approx(0.147, rel=0.05)
    assert r120 < 5e-4 * peak
    assert r30 > 10 * r120


def test_rigid_boom_has_no_quasi_static_deflection(model):
    qs = quasi_static_deflection_m(model.as_rigid(), np.radians([0.0, 40.0]), 32.4)
    assert qs.shape == (2, len(model.boom.fe.s_nodes)) and not qs.any()


def test_history_table_columns(run, model):
    """Bookkeeping: one quasi-static column per deflection column, same node and station."""
    r = run(10.0, "up")
    df = pd.DataFrame(history_columns(r, model))
    defl = [c for c in df.columns if c.startswith("defl_node")]
    qs = [c for c in df.columns if c.startswith("quasi_static_")]
    assert qs == ["quasi_static_" + c for c in defl]
    assert len(defl) == len(model.boom.fe.s_nodes)
    np.testing.assert_allclose(df[defl[-1]], r.node_deflection_m[:, -1])
    # at rest before the motion starts, the run sits at the quasi-static deflection
    assert df[qs[-1]].iloc[0] == pytest.approx(df[defl[-1]].iloc[0], rel=1e-6)


def test_simulated_chirp_follows_the_loaded_frequency_of_modes(run, model):
    """Independent check of what tip_response.png overlays: the ridge of the spectrogram of the
    simulated dynamic tip deflection (10 s up, 32.4 kN; time integration of the nonlinear
    equations) follows the first loaded boom frequency of the eigenvalue analysis of the crane
    at rest (modal.loaded_frequency_table), 1.37 -> 3.1 Hz over 10-70 deg. Measured: median
    2 %, worst 0.15 Hz (the ridge moves in 0.125 Hz bins)."""
    from flexcrane_cli.dynamics.modal import loaded_frequency_table
    from flexcrane_cli.io.figures import spectrogram_over_angle, spectrogram_window_s

    r = run(10.0, "up")
    dyn = r.node_deflection_m[:, -1] - quasi_static_deflection_m(model, r.theta, 32.4)[:, -1]
    th, f, amp = spectrogram_over_angle(r.t, r.theta_deg, dyn, spectrogram_window_s(10.0))
    band = (f > 1.0) & (f < 6.0)  # above the load swing (<= 0.35 Hz), below the 2nd boom mode
    ridge = f[band][np.argmax(amp[band], axis=0)]
    f2 = loaded_frequency_table(model, 32.4, th)["f2_Hz"].to_numpy()
    inner = (th >= 10.0) & (th <= 70.0)
    assert inner.sum() > 20
    assert np.all(np.abs(ridge[inner] - f2[inner]) <= 0.15 + 0.03 * f2[inner])
    assert np.median(np.abs(ridge[inner] / f2[inner] - 1)) < 0.03
    assert f2[inner].max() > 2 * f2[inner].min()  # it is a chirp: the test can see a wrong slope


def test_static_equilibrium_broadcasts_angles_and_loads(model):
    """Bookkeeping (the same formula, batched): every θ and load of one batched solve gives the
    η of solving that case alone, bit for bit on the second-order boom (docs/speed.md, round 3)."""
    from flexcrane_cli.dynamics.equations import static_equilibrium

    theta = np.radians(np.linspace(0.0, 80.0, 9))
    mass = np.linspace(500.0, 9000.0, 9)
    one_by_one = np.array([static_equilibrium(model, t, m)[0] for t, m in zip(theta, mass)])
    assert np.array_equal(static_equilibrium(model, theta, mass), one_by_one)
    same_load = static_equilibrium(model, theta, 3000.0)
    assert same_load.shape == (9, model.boom.n_modes)
    assert np.array_equal(same_load[4], static_equilibrium(model, theta[4], 3000.0)[0])
    # a sign error in the angle-dependent part would not survive: the sag changes with θ
    assert not np.allclose(same_load[0], same_load[-1])
