"""The validity flags of a run kept from its jack-only evaluation (docs/speed.md, "Validity
without re-runs").

A chart point's validity column holds the model-validity flags (docs/model.md §7) of the run
at the published load, over the part of the motion that decides the point. That load is one
the search has simulated already (the safe end of the final bracket is a sample), and every
hook load is integrated on its own steps: a second run at that load gives the same states.
So every search run keeps, instead of its states, what its flags need: per flag the largest
boom angle of a step where it fired (a full-range motion decides radius R over θ ≥ θ_R: the
flag fires there iff that angle is ≥ θ_R), and for the buckling check the steps whose Weyl
bound exceeds the limit (:func:`~.modal.buckling_exceeds`: the eigenvalue problems are solved
at the published loads only). The quantities are the ones of :func:`~.simulate.run_validity`
(tension, swing, tip deflection, the rope force along the boom), computed by the compiled
F_A resultants from the same states (:func:`~.compiled_resultants.load_resultants`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: The flags of :func:`~.simulate.validity_flags` a chart's validity column reports, in order.
FLAG_NAMES = ("slack_rope", "large_swing", "large_deflection", "buckling")


@dataclass(frozen=True)
class RunWitness:
    """What the validity flags of one run need (module docstring)."""

    theta_max_rad: tuple  # per flag of FLAG_NAMES[:3]: the largest θ where it fired; −inf: never
    buckling_steps: tuple  # (θ, θ̇, rope force along the boom) at the steps the bound cannot clear
    buckling_limit: float
    buckling_theta_max_rad: float | None = None  # known already (then no candidate steps)

    def flags(self, model, theta_min_rad: float = -math.inf) -> list[str]:
        """The flags that fire at a step with θ ≥ ``theta_min_rad`` (default: anywhere)."""
        from .modal import buckling_ratio_history

        out = [k for k, th in zip(FLAG_NAMES, self.theta_max_rad)
               if th > -math.inf and th >= theta_min_rad]
        if self.buckling_theta_max_rad is not None:
            if -math.inf < self.buckling_theta_max_rad >= theta_min_rad:
                out.append("buckling")
            return out
        th, thd, axial = self.buckling_steps
        part = th >= theta_min_rad
        if part.any() and np.any(buckling_ratio_history(model, th[part], thd[part], axial[part])
                                 > self.buckling_limit):
            out.append("buckling")
        return out


def _largest_angle(theta, fired) -> float:
    return float(theta[fired].max()) if fired.any() else -math.inf


def witnesses(model, settings, theta, theta_dot, wit) -> list[RunWitness]:
    """One :class:`RunWitness` per row of ``wit`` (rows, nt, 4: tension, rope force along the
    boom, swing, tip deflection at the output steps, finite; boom angles θ, θ̇ there), with
    the limits of ``settings`` (:func:`~.simulate.validity_flags`)."""
    from .modal import buckling_bound

    limit = settings.max_buckling_ratio
    L = model.geometry.tip_station
    out = []
    for row in wit:
        tension, axial, swing, tip = row.T
        fired = (tension <= 0.0, np.abs(np.degrees(swing)) > settings.max_swing_deg,
                 np.abs(tip) > settings.max_tip_deflection_fraction * L)
        maybe = (np.zeros(len(theta), bool) if model.rigid
                 else buckling_bound(model, theta, theta_dot, axial, limit))
        out.append(RunWitness(tuple(_largest_angle(theta, f) for f in fired),
                              (theta[maybe], theta_dot[maybe], axial[maybe]), limit))
    return out


def from_flags(validity) -> RunWitness:
    """The witness of the flags of a :class:`~.simulate.RunValidity` (the scipy engine's path)."""
    th = validity.theta
    none = np.zeros(0)
    return RunWitness(tuple(_largest_angle(th, validity.flags[k]) for k in FLAG_NAMES[:3]),
                      (none, none, none), validity.settings.max_buckling_ratio,
                      _largest_angle(th, validity.flags["buckling"]))
