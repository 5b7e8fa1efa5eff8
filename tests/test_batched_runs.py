"""The search's fast paths (issue 16): runs of different settings in one call, the validity
flags without the full post-processing, the buckling check with few eigenvalue problems, and
the operator-motion search in lock-step rounds."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from flexcrane_cli.charts.operator_curves import operator_settings, operator_tipping_loads
from flexcrane_cli.dynamics import modal
from flexcrane_cli.dynamics.simulate import (settings_from_config, simulate, simulate_batch,
                                             simulate_rows)


@pytest.fixture(scope="module")
def runs(cfg, model):
    """Full runs whose flags fire on part of the steps: swing (stop at 14 m), tip deflection
    (a heavy full-range run), buckling (limit lowered below the run's peak ratio)."""
    th14 = float(model.geometry.theta_at_radius(14.0))
    cases = [(operator_settings(cfg, "to_radius", 10.0, th14), 38.0),
             (settings_from_config(cfg, motion_time_s=10.0, direction="up"), 150.0),
             (replace(settings_from_config(cfg, motion_time_s=10.0, direction="down"),
                      max_buckling_ratio=0.025), 90.0)]
    return [(replace(st, load_kN=w), simulate(model, replace(st, load_kN=w))) for st, w in cases]


def test_validity_only_gives_the_flags_of_the_full_result(model, runs):
    """Second computation of the flags (states, tension −m_L(p̈ + g ŷ)·e, buckling screened)
    against postprocess (joint forces, full buckling history): equal at every step."""
    fired = set()
    for st, full in runs:
        (fast,) = simulate_batch(model, st, [st.load_kN], validity_only=True)
        np.testing.assert_array_equal(fast.theta, full.theta)
        # rear_tipping needs the joint forces (F_B, eq. 21 mirrored): the full result's only;
        # the chart's unloaded run bounds it instead (charts/standing.py)
        assert set(fast.flags) == set(full.flags) - {"rear_tipping"}
        for k, v in full.flags.items():
            if k == "rear_tipping":
                continue
            np.testing.assert_array_equal(fast.flags[k], v, err_msg=k)
            if 0 < v.sum() < len(v):
                fired.add(k)
    # the comparison means something: each flag fires on part of a run
    assert fired == {"large_swing", "large_deflection", "buckling"}


@pytest.mark.parametrize("engine", ["compiled", "scipy"])
def test_the_search_runs_witness_gives_the_flags_of_the_full_result(model, runs, engine):
    """Validity without a second run (docs/speed.md): the witness a jack-only run keeps
    (compiled: tension, swing, tip deflection and axial force from the compiled resultants;
    scipy: the flags of run_validity) gives postprocess's flags over θ ≥ θ_R for every θ_R
    and over the whole run."""
    for st, full in runs:
        st = replace(st, engine=engine)
        t, th, _, (wit,) = simulate_batch(model, st, [st.load_kN], jack_only=True, witness=True)
        np.testing.assert_array_equal(th, full.theta)
        for thr in [-np.inf, *np.linspace(th.min(), th.max(), 13)]:
            want = [k for k, v in full.flags.items() if k != "rear_tipping" and v[th >= thr].any()]
            assert wit.flags(model, thr) == want, (st.label(), thr)


def test_buckling_screen_equals_the_eigenvalue_of_every_step(model, runs):
    """Weyl bound + exact solve where needed == exact solve everywhere, at limits around the
    run's own peak; the bound holds at every step (it is an upper bound)."""
    st, full = runs[2]
    th, thd = full.theta, np.gradient(full.theta, full.t)
    axial = -st.load_kN * 1e3 * np.sin(th)  # any axial force history serves the comparison
    exact = modal.buckling_ratio_history(model, th, thd, axial)
    parts, extremes = modal._buckling_parts(model)
    c = modal._minus_KG(model, th, thd, axial)
    bound = sum(np.where(ck >= 0, ck * hi, ck * lo) for ck, (hi, lo) in zip(c, extremes))
    assert np.all(bound >= exact - 1e-12 * exact.max())
    for limit in (0.2 * exact.max(), 0.7 * exact.max(), 0.99 * exact.max(), 2 * exact.max()):
        np.testing.assert_array_equal(modal.buckling_exceeds(model, th, thd, axial, limit),
                                      exact > limit)


def test_rows_of_different_motions_equal_their_own_runs(cfg, model):
    """Bookkeeping: simulate_rows groups rows by motion; each row equals its run alone (the
    compiled engine integrates every row on its own steps)."""
    th = model.geometry.theta_at_radius(np.array([8.0, 14.0]))
    rows = [replace(operator_settings(cfg, "lmi_stop", 10.0, th[0]), load_kN=60.0),
            replace(operator_settings(cfg, "from_radius", 10.0, th[1]), load_kN=40.0),
            replace(operator_settings(cfg, "lmi_stop", 10.0, th[0]), load_kN=70.0)]
    got = simulate_rows(model, rows, jack_only=True)
    for st, (t, theta, FA) in zip(rows, got):
        t1, theta1, FA1 = simulate_batch(model, st, [st.load_kN], jack_only=True)
        np.testing.assert_array_equal(t, t1)
        np.testing.assert_allclose(FA, FA1[0], rtol=0, atol=1e-9 * np.abs(FA1).max())


def test_lockstep_search_equals_one_radius_at_a_time(cfg, model):
    """Bookkeeping: the rounds of all radii run together; every radius's search is its own,
    so its chart point is the one of a search at that radius alone."""
    radii = [9.0, 15.0]
    together, pts = operator_tipping_loads(model, cfg, "to_radius", 30.0, radii, 0.5)
    alone = [operator_tipping_loads(model, cfg, "to_radius", 30.0, [r], 0.5)[0][0] for r in radii]
    np.testing.assert_array_equal(together, alone)
    assert all(p.bracket_kN <= 0.5 + 1e-9 for p in pts)
    # the bracket is a bracket: fresh runs of the motion at R, below and at its ends
    for p in pts:
        st = operator_settings(cfg, "to_radius", 30.0, p.theta_rad)
        (_, th, lo), (_, _, hi) = simulate_rows(model, [replace(st, load_kN=p.lo_kN),
                                                        replace(st, load_kN=p.hi_kN)], jack_only=True)
        assert lo.min() > 0 >= hi.min() and th.min() >= p.theta_rad - 1e-9
