"""Prescribed piston extension rate v(t) = d|B0D|/dt (paper equation 20, docs/model.md §4).

Each profile gives the stroke increment, the rate and the acceleration in closed form,
vectorised over t. Profiles are normalised: unit cruise speed; :class:`PistonMotion` scales
them by v0, chosen so that the stroke covers the working range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi


def cycloidal_unit(t, t1: float, t2: float, t3: float):
    """Equation (20) with v0 = 1: cycloidal ramps 0–t1 up and t2–t3 down.

    Returns (distance, rate, acceleration). The ramps have zero acceleration at their ends.
    """
    t = np.clip(np.asarray(t, float), 0.0, t3)
    d = t3 - t2
    tau = np.clip(t - t2, 0.0, d)
    up = t <= t1
    down = t >= t2
    x_up = (t**2 / 2 + (t1 / TWO_PI) ** 2 * (np.cos(TWO_PI * t / t1) - 1)) / t1
    v_up = (t - t1 / TWO_PI * np.sin(TWO_PI * t / t1)) / t1
    a_up = (1 - np.cos(TWO_PI * t / t1)) / t1
    x_dn = t2 - t1 / 2 + tau - (tau**2 / 2 + (d / TWO_PI) ** 2 * (np.cos(TWO_PI * tau / d) - 1)) / d
    v_dn = 1 - (tau - d / TWO_PI * np.sin(TWO_PI * tau / d)) / d
    a_dn = -(1 - np.cos(TWO_PI * tau / d)) / d
    x = np.where(up, x_up, np.where(down, x_dn, t - t1 / 2))
    v = np.where(up, v_up, np.where(down, v_dn, 1.0))
    a = np.where(up, a_up, np.where(down, a_dn, 0.0))
    return x, v, a


def trapezoidal_unit(t, t1: float, t2: float, t3: float):
    """Constant-acceleration ramps (acceleration jumps at 0, t1, t2, t3); v0 = 1."""
    t = np.clip(np.asarray(t, float), 0.0, t3)
    d = t3 - t2
    tau = np.clip(t - t2, 0.0, d)
    up = t <= t1
    down = t >= t2
    x = np.where(up, t**2 / (2 * t1),
                 np.where(down, t2 - t1 / 2 + tau - tau**2 / (2 * d), t - t1 / 2))
    v = np.where(up, t / t1, np.where(down, 1 - tau / d, 1.0))
    a = np.where(up, 1 / t1, np.where(down, -1 / d, 0.0))
    # the jumps: zero outside the motion
    a = np.where((np.asarray(t) >= t3) | (np.asarray(t) < 0), 0.0, a)
    return x, v, a


def _scalar_unit(profile: str, t: float, t1: float, t2: float, t3: float):
    """Scalar twin of the unit profiles (same formulas, math instead of numpy)."""
    t = min(max(t, 0.0), t3)
    d = t3 - t2
    if profile == "cycloidal":
        if t <= t1:
            w = TWO_PI / t1
            return ((t * t / 2 + (math.cos(w * t) - 1) / (w * w)) / t1,
                    (t - math.sin(w * t) / w) / t1, (1 - math.cos(w * t)) / t1)
        if t < t2:
            return t - t1 / 2, 1.0, 0.0
        tau, w = t - t2, TWO_PI / d
        return (t2 - t1 / 2 + tau - (tau * tau / 2 + (math.cos(w * tau) - 1) / (w * w)) / d,
                1 - (tau - math.sin(w * tau) / w) / d, -(1 - math.cos(w * tau)) / d)
    if t <= t1:
        return t * t / (2 * t1), t / t1, 1 / t1
    if t < t2:
        return t - t1 / 2, 1.0, 0.0
    tau = t - t2
    return t2 - t1 / 2 + tau - tau * tau / (2 * d), 1 - tau / d, -1 / d


PROFILES = {"cycloidal": cycloidal_unit, "trapezoidal": trapezoidal_unit}


@dataclass(frozen=True)
class PistonMotion:
    """Stroke s(t) from s_start to s_end in the motion time with ramps t1 and t3 − t2.

    v0 = (s_end − s_start) / (T − t1/2 − (t3 − t2)/2): both profiles have this mean-speed
    deficit of half a ramp each. A negative v0 retracts (downward motion).
    """

    profile: str
    s_start: float
    s_end: float
    motion_time_s: float
    ramp_up_s: float
    ramp_down_s: float

    @property
    def t1(self) -> float:
        return self.ramp_up_s

    @property
    def t2(self) -> float:
        return self.motion_time_s - self.ramp_down_s

    @property
    def v0(self) -> float:
        return (self.s_end - self.s_start) / (self.motion_time_s - self.ramp_up_s / 2
                                              - self.ramp_down_s / 2)

    def __call__(self, t):
        """(s, ṡ, s̈) at times t."""
        x, v, a = PROFILES[self.profile](t, self.t1, self.t2, self.motion_time_s)
        return self.s_start + self.v0 * x, self.v0 * v, self.v0 * a

    def at(self, t: float) -> tuple[float, float, float]:
        """(s, ṡ, s̈) at one time, in plain floats (the integrator's fast path)."""
        x, v, a = _scalar_unit(self.profile, float(t), self.t1, self.t2, self.motion_time_s)
        return self.s_start + self.v0 * x, self.v0 * v, self.v0 * a

    def breakpoints(self) -> list[float]:
        """Times where the acceleration has a kink or jump (integrator restart points)."""
        return sorted({0.0, self.t1, self.t2, self.motion_time_s})


def luffing_motion(geometry, theta_range_rad, direction: str, profile: str, motion_time_s: float,
                   ramp_s: float) -> tuple[PistonMotion, float, float]:
    """The stroke motion that luffs the boom over its working range (docs/model.md §4).

    ``up`` runs from the first angle of the range to the second, ``down`` back; the stroke
    ends are |B0D| at those angles. Returns the motion and the start and end angles.
    """
    lo, hi = theta_range_rad
    th0, th1 = (lo, hi) if direction == "up" else (hi, lo)
    mot = PistonMotion(profile, float(geometry.stroke_m(th0)), float(geometry.stroke_m(th1)),
                       motion_time_s, ramp_s, ramp_s)
    return mot, th0, th1
