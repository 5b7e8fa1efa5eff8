"""Hollow-polygon section properties of the boom (docs/model.md §3).

The section is the outer contour minus the inner one. Area and second moment come from the
exact polygon (Green's theorem) formulas. Coordinates: y along the height h (the bending
plane), z along the width b; the bending stiffness is E * I about the z axis.
"""
from __future__ import annotations

import math

import numpy as np


def polygon_area_and_moment(y: np.ndarray, z: np.ndarray):
    """Area, centroid y_c and second moment about the centroidal z axis of a simple polygon.

    Vertices in order along the last axis (either orientation). Exact for straight edges:
    A = ½ Σ (z_i y_{i+1} − z_{i+1} y_i), I_z = (1/12) Σ cross_i (y_i² + y_i y_{i+1} + y_{i+1}²).
    One polygon (1-D arrays): three floats; a batch (…, n_vertices): three arrays (…).
    """
    y = np.asarray(y, float)
    z = np.asarray(z, float)
    y1 = np.concatenate([y[..., 1:], y[..., :1]], axis=-1)  # vertex i + 1 (cyclic)
    z1 = np.concatenate([z[..., 1:], z[..., :1]], axis=-1)
    cross = z * y1 - z1 * y
    area = 0.5 * cross.sum(-1)
    sign = np.where(area >= 0, 1.0, -1.0)
    area = area * sign
    y_c = sign * (cross * (y + y1)).sum(-1) / (6.0 * area)
    i_origin = sign * (cross * (y * y + y * y1 + y1 * y1)).sum(-1) / 12.0
    i_c = i_origin - area * y_c**2
    if y.ndim == 1:
        return float(area), float(y_c), float(i_c)
    return area, y_c, i_c


def octagon_vertices(h, b, c: float) -> tuple[np.ndarray, np.ndarray]:
    """An h × b rectangle centred on the origin with 45° corner chamfers of leg c (a rectangle
    for c ≤ 0). Scalars h, b: the vertices (y, z), each (8,) or (4,); arrays h, b of one
    shape (…): vertices along a last axis (…, 8)."""
    hy, hz = np.asarray(h, float) / 2, np.asarray(b, float) / 2
    if c <= 0:
        y = [-hy, -hy, hy, hy]
        z = [-hz, hz, hz, -hz]
    else:
        y = [-hy, -hy, -hy + c, hy - c, hy, hy, hy - c, -hy + c]
        z = [-hz + c, hz - c, hz, hz, hz - c, -hz + c, -hz, -hz]
    return np.stack(np.broadcast_arrays(*y), -1), np.stack(np.broadcast_arrays(*z), -1)


def hollow_octagon_properties(h, b, t: float, c: float):
    """Area A and second moment I of an octagonal box of wall t (docs/model.md §3).

    The inner contour is the outer one offset inwards by t: an (h − 2t) × (b − 2t) rectangle
    with chamfer leg c − (2 − √2) t. Returns (A in m², I in m⁴): floats for scalar h, b;
    arrays for arrays h, b (one polygon formula over all sections at once).
    """
    h, b = np.asarray(h, float), np.asarray(b, float)
    a_out, _, i_out = polygon_area_and_moment(*octagon_vertices(h, b, c))
    c_in = max(c - (2.0 - math.sqrt(2.0)) * t, 0.0) if c > 0 else 0.0
    a_in, _, i_in = polygon_area_and_moment(*octagon_vertices(h - 2 * t, b - 2 * t, c_in))
    return a_out - a_in, i_out - i_in


def section_properties(shape: str, h, b, t: float, c: float):
    """Vectorised A(s), I(s) for arrays of heights and widths (one batched polygon formula)."""
    h = np.atleast_1d(np.asarray(h, float))
    b = np.atleast_1d(np.asarray(b, float))
    cc = c if shape == "octagonal_box" else 0.0
    h, b = np.broadcast_arrays(h, b)
    return hollow_octagon_properties(h, b, t, cc)


def lateral_section_properties(shape: str, h, b, t: float, c: float):
    """A(s) and the lateral second moment I_lat(s): bending out of the plane of h, about the
    section's axis along h (docs/slewing_motion.md §3). The section turned by 90°: the same
    polygon formulas with h and b exchanged (the contour is symmetric in both axes)."""
    return section_properties(shape, b, h, t, c)


def tube_area(outer_diameter: float, inner_diameter: float) -> float:
    return math.pi / 4.0 * (outer_diameter**2 - inner_diameter**2)
