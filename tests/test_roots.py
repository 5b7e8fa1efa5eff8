"""charts/roots.brent_root against scipy.optimize.brentq (the reference: the same method, which
it replaces to spare a sweep the import): the same root to the last bit on smooth, steep, flat,
kinked and one-sided functions, and on the chart's own static solve."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from flexcrane_cli.charts.roots import brent_root

CASES = [
    (lambda x: x**3 - 2 * x - 5, 2.0, 3.0),
    (lambda x: math.cos(x) - x, 0.0, 1.0),
    (lambda x: math.exp(x) - 1e6, 0.0, 20.0),
    (lambda x: (x - 1.0) ** 9, 0.0, 1.7),  # flat at the root: bisection steps
    (lambda x: x - 0.3 if x < 0.5 else 10 * (x - 0.5) + 0.2, 0.0, 3.0),  # kinked
    (lambda x: math.atan(1e4 * (x - 0.123)), -1.0, 1.0),  # steep
    (lambda x: 1.0 / (x - 0.7) + 2.0, 0.0, 0.69),  # a pole beside the bracket
    (lambda x: -x, -1.0, 2.0),  # decreasing
    (lambda x: x, 0.0, 1.0),  # a root at an end
]


@pytest.mark.parametrize("k", range(len(CASES)))
@pytest.mark.parametrize("xtol, rtol", [(1e-12, 4 * np.finfo(float).eps), (1e-6, 1e-12), (1e-3, 1e-9)])
def test_same_root_as_scipy(k, xtol, rtol):
    f, a, b = CASES[k]
    try:
        ref = brentq(f, a, b, xtol=xtol, rtol=rtol)
    except RuntimeError:  # scipy's does not converge in 100 iterations: neither does ours
        with pytest.raises(RuntimeError, match="no convergence"):
            brent_root(f, a, b, xtol=xtol, rtol=rtol)
        return
    got = brent_root(f, a, b, xtol=xtol, rtol=rtol)
    assert got == ref
    if xtol <= 1e-10:  # a root, not just scipy's number
        assert abs(f(got)) < 1e-5


def test_random_cubics_bit_for_bit():
    rng = np.random.default_rng(7)
    for _ in range(200):
        r = np.sort(rng.uniform(-5, 5, 3))
        c = rng.uniform(0.1, 10)

        def f(x):
            return c * (x - r[0]) * (x - r[1]) * (x - r[2])

        a = rng.uniform((r[0] + r[1]) / 2, r[1])  # only the middle root inside
        b = rng.uniform(r[1], (r[1] + r[2]) / 2)
        if not f(a) * f(b) < 0:
            continue
        assert brent_root(f, a, b, 1e-10, 1e-12) == brentq(f, a, b, xtol=1e-10, rtol=1e-12)


def test_sagged_static_tipping_load_as_with_scipy(model, monkeypatch):
    """The chart's use (tipping.static_tipping_load_sagged_N): the same loads as with scipy's."""
    from flexcrane_cli.charts import roots, tipping

    theta = model.geometry.theta_at_radius(np.array([4.0, 9.0, 17.0]))
    ours = tipping.static_tipping_load_sagged_N(model, theta)
    monkeypatch.setattr(roots, "brent_root", lambda f, a, b, xtol, rtol: brentq(f, a, b, xtol=xtol, rtol=rtol))
    assert np.array_equal(ours, tipping.static_tipping_load_sagged_N(model, theta))
    assert np.all(np.isfinite(ours))


def test_bad_brackets():
    with pytest.raises(ValueError, match="opposite signs"):
        brent_root(lambda x: x * x + 1, -1.0, 1.0, 1e-9, 1e-12)
    with pytest.raises(ValueError, match="xtol"):
        brent_root(lambda x: x, -1.0, 1.0, 0.0, 1e-12)
    with pytest.raises(RuntimeError, match="no convergence"):
        brent_root(lambda x: (x - 0.1) ** 9, -1.0, 1.0, 1e-300, 0.0, max_iterations=3)
