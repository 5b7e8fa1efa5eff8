"""Hollow-polygon section properties of the boom (docs/model.md §3).

The section is the outer contour minus the inner one. Area and second moment come from the
exact polygon (Green's theorem) formulas. Coordinates: y along the height h (the bending
plane), z along the width b; the bending stiffness is E * I about the z axis.
"""
from __future__ import annotations

import math

import numpy as np


def polygon_area_and_moment(y: np.ndarray, z: np.ndarray) -> tuple[float, float, float]:
    """Area, centroid y_c and second moment about the centroidal z axis of a simple polygon.

    Vertices in order (either orientation). Exact for straight edges:
    A = ½ Σ (z_i y_{i+1} − z_{i+1} y_i), I_z = (1/12) Σ cross_i (y_i² + y_i y_{i+1} + y_{i+1}²).
    """
    y = np.asarray(y, float)
    z = np.asarray(z, float)
    y1, z1 = np.roll(y, -1), np.roll(z, -1)
    cross = z * y1 - z1 * y
    area = 0.5 * cross.sum()
    sign = 1.0 if area >= 0 else -1.0
    area *= sign
    y_c = sign * (cross * (y + y1)).sum() / (6.0 * area)
    i_origin = sign * (cross * (y * y + y * y1 + y1 * y1)).sum() / 12.0
    return float(area), float(y_c), float(i_origin - area * y_c**2)


def octagon_vertices(h: float, b: float, c: float) -> tuple[np.ndarray, np.ndarray]:
    """An h × b rectangle centred on the origin with 45° corner chamfers of leg c."""
    if c <= 0:
        return (np.array([-h / 2, -h / 2, h / 2, h / 2]), np.array([-b / 2, b / 2, b / 2, -b / 2]))
    hy, hz = h / 2, b / 2
    y = np.array([-hy, -hy, -hy + c, hy - c, hy, hy, hy - c, -hy + c])
    z = np.array([-hz + c, hz - c, hz, hz, hz - c, -hz + c, -hz, -hz])
    return y, z


def hollow_octagon_properties(h: float, b: float, t: float, c: float) -> tuple[float, float]:
    """Area A and second moment I of an octagonal box of wall t (docs/model.md §3).

    The inner contour is the outer one offset inwards by t: an (h − 2t) × (b − 2t) rectangle
    with chamfer leg c − (2 − √2) t. Returns (A in m², I in m⁴).
    """
    a_out, _, i_out = polygon_area_and_moment(*octagon_vertices(h, b, c))
    c_in = max(c - (2.0 - math.sqrt(2.0)) * t, 0.0) if c > 0 else 0.0
    a_in, _, i_in = polygon_area_and_moment(*octagon_vertices(h - 2 * t, b - 2 * t, c_in))
    return a_out - a_in, i_out - i_in


def section_properties(shape: str, h, b, t: float, c: float):
    """Vectorised A(s), I(s) for arrays of heights and widths."""
    h = np.atleast_1d(np.asarray(h, float))
    b = np.atleast_1d(np.asarray(b, float))
    cc = c if shape == "octagonal_box" else 0.0
    props = np.array([hollow_octagon_properties(hh, bb, t, cc) for hh, bb in zip(h, b)])
    return props[:, 0], props[:, 1]


def lateral_section_properties(shape: str, h, b, t: float, c: float):
    """A(s) and the lateral second moment I_lat(s): bending out of the plane of h, about the
    section's axis along h (docs/slewing_motion.md §3). The section turned by 90°: the same
    polygon formulas with h and b exchanged (the contour is symmetric in both axes)."""
    return section_properties(shape, b, h, t, c)


def tube_area(outer_diameter: float, inner_diameter: float) -> float:
    return math.pi / 4.0 * (outer_diameter**2 - inner_diameter**2)
