"""The outrigger footprint in plan: the jack contacts, the support polygon's edges and the
weights that stay with the carrier or turn with the superstructure (README "Slewing sectors",
docs/slewing_motion.md). Pure geometry of a config's ``footprint`` section.

Plan frame: x as the boom plane's x at slew angle 0, y lateral (left), z up; the jack
contacts lie at the ground height z_g (the height of ``points.jack_front_m``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

EDGE_NAMES = ("front", "left", "rear", "right")  # edge k runs from jack k to jack k+1
JACK_KEYS = ("jack_front_right_m", "jack_front_left_m", "jack_rear_left_m", "jack_rear_right_m")


@dataclass(frozen=True)
class Footprint:
    """The carrier's jacks and weights in plan, and the superstructure's turning weights."""

    jacks_xy_m: np.ndarray  # (4, 2): front right, front left, rear left, rear right (anticlockwise)
    ground_z_m: float  # height of the jack contacts in the boom plane
    slew_axis_xy_m: np.ndarray  # (2,) S in plan
    slew_axis_x_plane_m: float  # x_S in the boom plane (points.slew_axis_x_m)
    carrier_weight_N: float
    carrier_cg_xy_m: np.ndarray  # (2,)
    turning_weights_N: np.ndarray  # (k,) superstructure, counterweight
    turning_x_m: np.ndarray  # (k,) their x in the boom plane
    #: (k,) their heights (frame of ``points``): footprint.superstructure_cg_z_m for both (the
    #: counterweight is taken at the superstructure's height); None when not given (at rest
    #: the heights do not matter; the slewing motion needs them)
    turning_z_m: np.ndarray | None = None


@dataclass(frozen=True)
class Edges:
    """Edges of the support polygon: start point, outward unit normal, lever a_e (m)."""

    point_m: np.ndarray  # (4, 2)
    normal: np.ndarray  # (4, 2)
    lever_m: np.ndarray  # (4,) largest distance of a jack from the edge line

    @property
    def normal_angle_rad(self) -> np.ndarray:
        return np.arctan2(self.normal[:, 1], self.normal[:, 0])


def support_edges(jacks_xy_m) -> Edges:
    """Edges of the convex polygon of the jacks (anticlockwise in plan)."""
    P = np.asarray(jacks_xy_m, float)
    Q = np.roll(P, -1, axis=0)
    t = Q - P
    t = t / np.linalg.norm(t, axis=1)[:, None]
    n = np.stack([t[:, 1], -t[:, 0]], -1)  # right of the direction of travel = outward
    dist = -((P[None, :, :] - P[:, None, :]) * n[:, None, :]).sum(-1)  # (edge, jack), inside > 0
    return Edges(P, n, dist.max(1))


def footprint_from_config(cfg) -> Footprint:
    """The footprint of a config with a ``footprint`` section. The carrier carries the rest of
    chassis.weight_N, its centre x chosen so that the chassis' weight still acts at
    points.chassis_cg_x_m at ψ = 0 (so ψ = 0 reproduces equation (21))."""
    f, c, p = cfg.footprint, cfg.chassis, cfg.points
    jacks = np.array([getattr(f, k) for k in JACK_KEYS], float)
    w_car = c.weight_N - f.superstructure_weight_N
    x_car = (c.weight_N * p.chassis_cg_x_m - f.superstructure_weight_N * f.superstructure_cg_x_m) / w_car
    weights = [f.superstructure_weight_N] + ([c.counterweight_N] if c.counterweight_N > 0 else [])
    xs = [f.superstructure_cg_x_m] + ([c.counterweight_x_m] if c.counterweight_N > 0 else [])
    z = getattr(f, "superstructure_cg_z_m", None)
    return Footprint(jacks, float(p.jack_front_m[1]), np.array([p.slew_axis_x_m, f.slew_axis_y_m]),
                     float(p.slew_axis_x_m), float(w_car), np.array([x_car, f.carrier_cg_y_m]),
                     np.array(weights, float), np.array(xs, float),
                     None if z is None else np.full(len(weights), float(z)))
