"""Brent's root finder on a bracket, for the chart's static solves (docs/speed.md, round 3).

The method of R. P. Brent, *Algorithms for Minimization without Derivatives* (1973), ch. 4, in
the variant of ``scipy.optimize.brentq`` (inverse quadratic or linear interpolation, a bisection
whenever the interpolated step is not short enough): the same steps in the same order, so the
same root to the last bit (tests/test_roots.py compares the two). Written here because
importing ``scipy.optimize`` for it cost ≈ 0.17 s of every sweep's serial start.
"""
from __future__ import annotations

import math
from typing import Callable

#: Largest number of iterations (scipy's default)
MAX_ITERATIONS = 100


def _negative(x: float) -> bool:
    """The sign bit (C's signbit: −0.0 and a NaN with its sign bit set count as negative)."""
    return math.copysign(1.0, x) < 0


def brent_root(f: Callable[[float], float], a: float, b: float, xtol: float, rtol: float,
               max_iterations: int = MAX_ITERATIONS) -> float:
    """A root of ``f`` in [a, b] (f(a) and f(b) of opposite signs) to within
    ``xtol + rtol·|x|``. Raises ValueError if the signs are equal, RuntimeError if it has
    not converged after ``max_iterations``."""
    if not xtol > 0:
        raise ValueError(f"xtol must be > 0, got {xtol}")
    x_pre, x_cur = float(a), float(b)
    f_pre, f_cur = float(f(x_pre)), float(f(x_cur))
    if f_pre == 0:
        return x_pre
    if f_cur == 0:
        return x_cur
    if _negative(f_pre) == _negative(f_cur):
        raise ValueError("f(a) and f(b) must have opposite signs")
    x_blk = f_blk = s_pre = s_cur = 0.0
    for _ in range(max_iterations):
        if f_pre != 0 and f_cur != 0 and _negative(f_pre) != _negative(f_cur):
            x_blk, f_blk = x_pre, f_pre  # the bracket's other end
            s_pre = s_cur = x_cur - x_pre
        if abs(f_blk) < abs(f_cur):  # x_cur: the end with the smaller |f|
            x_pre, x_cur, x_blk = x_cur, x_blk, x_cur
            f_pre, f_cur, f_blk = f_cur, f_blk, f_cur
        delta = (xtol + rtol * abs(x_cur)) / 2
        s_bis = (x_blk - x_cur) / 2
        if f_cur == 0 or abs(s_bis) < delta:
            return x_cur
        if abs(s_pre) > delta and abs(f_cur) < abs(f_pre):
            if x_pre == x_blk:  # secant (linear interpolation)
                s_try = -f_cur * (x_cur - x_pre) / (f_cur - f_pre)
            else:  # inverse quadratic interpolation
                d_pre = (f_pre - f_cur) / (x_pre - x_cur)
                d_blk = (f_blk - f_cur) / (x_blk - x_cur)
                s_try = -f_cur * (f_blk * d_blk - f_pre * d_pre) / (d_blk * d_pre * (f_blk - f_pre))
            if 2 * abs(s_try) < min(abs(s_pre), 3 * abs(s_bis) - delta):
                s_pre, s_cur = s_cur, s_try  # a short interpolated step
            else:
                s_pre = s_cur = s_bis
        else:
            s_pre = s_cur = s_bis
        x_pre, f_pre = x_cur, f_cur
        x_cur += s_cur if abs(s_cur) > delta else (delta if s_bis > 0 else -delta)
        f_cur = float(f(x_cur))
    raise RuntimeError(f"no convergence in {max_iterations} iterations (last x = {x_cur})")
