"""The chart search (docs/model.md §6.4): bracket semantics on synthetic g(W), the first guess,
and the COLES 930 chart reproduced with few simulations."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from flexcrane_cli.charts.tipping import SearchLog, bracket_search

TOL = 0.1  # kN


def _counted(g):
    """g(W) for arrays of loads, as the search's g_of_loads (n_loads, n_columns)."""
    def g_of_loads(loads):
        return np.array([g(w) for w in loads])
    return g_of_loads


def _check_semantics(g, brackets, samples, tol=TOL):
    """The chart point's definition: g(lo) > 0 ≥ g(hi), hi − lo ≤ tol, and no sampled load
    below hi tips (the bracket is the one below the lowest sampled W that tips)."""
    W = np.array(sorted(samples))
    G = np.array([samples[w] for w in W])
    for i, (lo, hi, plus, minus) in enumerate(brackets):
        assert 0 < hi - lo <= tol * (1 + 1e-9)
        assert g(lo)[i] > 0 >= g(hi)[i]
        assert np.all(G[W < hi, i] > 0)


def test_non_affine_g_with_far_off_guesses():
    """g curved (quadratic) in W, a single root per column; guesses 0.3×, 1× and 3× the root:
    the bracket holds the root, in few evaluations (the secant steps, not ×0.5 / ×1.5)."""
    roots = np.array([40.0, 120.0, 400.0])

    def g(w):
        return 300.0 * (roots - w) * (1.0 + w / roots)  # N; falls with w, curved

    for factor in (0.3, 1.0, 3.0):
        log = SearchLog()
        out = bracket_search(_counted(g), factor * roots, TOL, (0.97, 1.03), log=log)
        _check_semantics(g, out, log.samples)
        for (lo, hi, _, _), r in zip(out, roots):
            assert lo < r <= hi
        # measured: 20 (1×), 30 (0.3×, 3×) loads for the three columns
        assert log.n_simulations <= (24 if factor == 1.0 else 40)


def _sawtooth_g(roots, slope=300.0, amplitude=900.0, period=1.7):
    """g = slope (W0 − W) + amplitude · sawtooth(W / period): several roots within
    ±amplitude/slope of W0 (a sawtooth with jumps from −A to +A)."""
    def g(w):
        saw = 2.0 * ((w / period) % 1.0) - 1.0
        return slope * (roots - w) + amplitude * saw
    return g


@pytest.mark.parametrize("offset", [-0.05, 0.0, 0.08])
def test_sawtooth_g_keeps_the_bracket_semantics(offset):
    """A non-monotone, discontinuous g (several roots per column): every bracket still straddles
    a true sign change, within the tolerance, below every sampled load that tips; the midpoint
    safeguard makes it converge (without it the regula-falsi pair stalls on the jumps)."""
    roots = np.array([55.0, 81.3, 150.0, 233.0])
    g = _sawtooth_g(roots)
    log = SearchLog()
    out = bracket_search(_counted(g), roots * (1 + offset), TOL, (0.97, 1.03), log=log,
                         max_rounds=25)
    _check_semantics(g, out, log.samples)


def test_kinked_g_converges_by_the_midpoint_safeguard():
    """g steep below the root and flat above it (a kink): the regula-falsi/quadratic estimate
    sits near the flat end and its pair creeps by 0.45 tol a round; the midpoint added when a
    bracket fails to halve closes it within the rounds allowed."""
    roots = np.array([70.0, 140.0])

    def g(w):
        d = roots - w
        return np.where(d > 0, 3e4 * d, 3.0 * d)  # N

    log = SearchLog()
    out = bracket_search(_counted(g), roots, TOL, (0.97, 1.03), log=log, max_rounds=25)
    _check_semantics(g, out, log.samples)
    for (lo, hi, _, _), r in zip(out, roots):
        assert lo < r <= hi


def test_lowest_sampled_tip_decides():
    """g tips in a dip [60, 62] kN below the main root 80 kN; once the scan has a load in the
    dip, the chart point is the dip's lower edge (the smallest W with g ≤ 0), not 80 kN."""
    def g(w):
        base = 300.0 * (80.0 - np.asarray(w))
        dip = np.where((w >= 60.0) & (w <= 62.0), -8000.0, 0.0)
        return np.atleast_1d(base + dip)

    log = SearchLog()
    out = bracket_search(_counted(g), np.array([61.0 / 0.97]), TOL, (0.97, 1.03), log=log)
    _check_semantics(g, out, log.samples)
    lo, hi = out[0][:2]
    assert lo < 60.0 <= hi


def test_fragility_band_of_an_affine_g():
    """g = k (W0 − W): the band is W0 ∓ f·W_tip/k in closed form; the probe beyond the
    bracket supplies the −f·W sample the search would otherwise lack."""
    W0, k, f = 80.0, 300.0, 0.05

    def g(w):
        return np.atleast_1d(k * (W0 - w))

    log = SearchLog()
    lo, hi, plus, minus = bracket_search(_counted(g), np.array([W0]), TOL, (0.97, 1.03), f,
                                         log=log)[0]
    half = f * 0.5 * (lo + hi) * 1e3 / k
    assert plus == pytest.approx(W0 - half, rel=1e-9)
    assert minus == pytest.approx(W0 + half, rel=1e-9)


def test_sagged_static_tipping_load(cfg, model):
    """The first guess's static sag correction against the test's own statics (the deflected
    crane's moment balance of tests/test_dynamics, brentq, which leaves out the foreshortening):
    linear boom 1e-8; second order within 0.1 % (measured 0.06 % at 6 m: the foreshortening
    moves the masses back, of a 9 % sag effect); a rigid boom gives the closed form exactly;
    the sag lowers the load (the tip moves out)."""
    from flexcrane_cli.config.reading import parse_config
    from flexcrane_cli.model.crane import build_model
    from flexcrane_cli.charts.tipping import static_tipping_load_N, static_tipping_load_sagged_N
    from tests.test_tipping import _static_flexible_tipping_load_kN

    data = cfg.model_dump(mode="json")
    data["boom"]["theory"] = "linear"
    linear = build_model(parse_config(data))
    theta = model.geometry.theta_at_radius(np.array([6.0, 12.0, 17.0]))
    for m, rtol in ((linear, 1e-8), (model, 1e-3)):
        sagged = static_tipping_load_sagged_N(m, theta) / 1e3
        reference = np.array([_static_flexible_tipping_load_kN(m, th) for th in theta])
        np.testing.assert_allclose(sagged, reference, rtol=rtol)
        assert np.all(sagged < static_tipping_load_N(m, theta) / 1e3)
    rigid = model.as_rigid()
    np.testing.assert_allclose(static_tipping_load_sagged_N(rigid, theta),
                               static_tipping_load_N(rigid, theta), rtol=1e-9)
    # bookkeeping: the first guess is the rigid value × sagged / rigid static
    from flexcrane_cli.charts.tipping import first_guess_kN

    rigid_static_kN = static_tipping_load_N(model, theta) / 1e3
    np.testing.assert_allclose(first_guess_kN(model, rigid_static_kN, theta),
                               static_tipping_load_sagged_N(model, theta) / 1e3, rtol=1e-12)


def test_search_reproduces_the_repository_chart_with_few_simulations(cfg, model):
    """T = 10 s down, 6, 10 and 14 m (at 6 m the rigid guess is 2.8× the flexible chart, the
    sag-corrected one still 1.8×): the search with the config's scan factors reproduces
    charts/coles930 within the tolerance, with at most 33 simulations (measured: 25 with the
    two rigid runs; the earlier search, 6 scan factors, spent 18 on its first scan alone)."""
    from pathlib import Path

    from flexcrane_cli.dynamics.simulate import settings_from_config
    from flexcrane_cli.charts.tipping import dynamic_tipping_loads, first_guess_kN, rigid_tipping_loads_kN

    radii = np.array([6.0, 10.0, 14.0])
    st = settings_from_config(cfg, motion_time_s=10.0, direction="down")
    log = SearchLog()
    guess = first_guess_kN(model, rigid_tipping_loads_kN(model, st, radii, log),
                           model.geometry.theta_at_radius(radii))
    pts = dynamic_tipping_loads(model, st, radii, cfg.chart.tolerance_kN, guess,
                                scan_factors=tuple(cfg.chart.scan_factors_of_rigid),
                                fragility_fraction=cfg.chart.fragility_fraction_of_load, log=log)
    chart = pd.read_csv(Path(__file__).resolve().parents[1] / "charts/coles930/load_chart.csv")
    stored = chart[(chart.motion == "full") & (chart.direction == "down")
                   & (chart.motion_time_s == 10)].set_index("radius_m")
    for p in pts:
        assert p.bracket_kN <= cfg.chart.tolerance_kN + 1e-9
        assert abs(p.tipping_load_kN - stored.tipping_load_kN[p.radius_m]) <= cfg.chart.tolerance_kN
        assert p.fragile_plus_kN < p.lo_kN < p.hi_kN < p.fragile_minus_kN
    assert log.n_simulations <= 33


def test_batches_are_bounded_whatever_the_number_of_radii(monkeypatch):
    """Bookkeeping for the memory bound (docs/chart_search.md, "Fewer simulations"): the search integrates at
    most tipping.BATCH_LOADS loads at once and the validity check at most
    chart.VALIDITY_BATCH_LOADS full runs, however many radii; the flags still reach every
    radius."""
    from types import SimpleNamespace

    import flexcrane_cli.charts.chart as chart
    from flexcrane_cli.charts.tipping import BATCH_LOADS

    sizes = []

    def g_of_loads(loads):
        sizes.append(len(loads))
        return np.array([300.0 * (roots - w) for w in loads])

    roots = np.linspace(40.0, 400.0, 120)
    bracket_search(g_of_loads, roots, TOL, (0.97, 1.03))
    assert max(sizes) <= BATCH_LOADS and sizes[0] > 0.75 * BATCH_LOADS  # split evenly

    runs = []

    def fake_batch(model, settings, loads, **kw):
        runs.append(len(loads))
        theta = np.linspace(0.0, 1.0, 11)
        return [SimpleNamespace(settings=SimpleNamespace(load_kN=w), theta=theta,
                                flags=dict(large_swing=theta < 0.3))
                for w in loads]

    monkeypatch.setattr(chart, "simulate_batch", fake_batch)
    loads = np.arange(1.0, 51.0)
    theta_R = np.where(loads % 3 == 0, 0.9, 0.2)  # the flag fires below θ = 0.3 only
    flags = chart._validity_at(None, None, loads, theta_R)
    assert max(runs) <= chart.VALIDITY_BATCH_LOADS and sum(runs) == len(loads)
    assert flags == ["ok" if t == 0.9 else "large_swing" for t in theta_R]
