"""The boom's positions of a manufacturer's table and range diagram (docs/lift_planning.md §5):
per radius the boom angle and the hook height, and the boom's line from foot to head.

Pure geometry of the undeformed (rigid) boom, as manufacturers print it: the radius is the
horizontal distance from the slew axis to the boom head C (where the rope hangs), the boom
angle θ from the horizontal, the **hook height** the height of the boom head above the ground
(the jack contacts, ``points.jack_front_m`` y): the highest the hook can be, the hook block
and the rope's shortest hanging length not deducted (they are the crane's own equipment)."""
from __future__ import annotations

import numpy as np

from .linkage import CraneGeometry


def boom_positions(geometry: CraneGeometry, radii_m) -> dict[str, np.ndarray]:
    """Per radius: ``boom_angle_deg``, ``hook_height_m``, and the boom's foot and head in the
    range diagram's frame (x: from the slew axis, y: above the ground): ``foot_xy_m`` (2,),
    ``head_xy_m`` (n, 2)."""
    r = np.atleast_1d(np.asarray(radii_m, float))
    th = geometry.theta_at_radius(r)
    ground = geometry.jack_front[1]
    head_y = geometry.A0[1] + geometry.tip_station * np.sin(th) - ground
    foot = np.array([geometry.A0[0] - geometry.slew_axis_x, geometry.A0[1] - ground])
    return dict(boom_angle_deg=np.degrees(th), hook_height_m=head_y, foot_xy_m=foot,
                head_xy_m=np.column_stack([r, head_y]))

