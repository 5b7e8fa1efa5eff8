"""Points along the boom chosen by station (docs/simulate.md, "Plotted boom points").

A station is a distance s (m) from the boom foot A0 along the undeformed boom, or a name:

- a name of ``boom.stations`` (for the COLES 930: ``A0``, ``G``, ``C``);
- ``A``: the lift-cylinder bracket, ``boom.bracket_station_m``;
- ``foot_span_mid``: halfway between A0 and A; ``tip_span_mid``: halfway between A and the tip;
- ``mid``: half the boom length; ``tip``: the boom tip C (``boom.length_m``).

Each plotted station is shown at the mesh node nearest to it (the first of two equally near).
The default ``[foot_span_mid, mid, tip]`` means the same thing on every crane and mesh: a point
of the short foot span A0-A (which barely deflects), the middle of the boom and its tip. The
COLES 930 config lists the paper's stations instead, ``[G, 10.75, tip]`` (its nodes 3, 8 and 13:
G, the middle of the span G-C, the tip).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:  # numpy is imported where it is used: the config imports this module
    import numpy as np

DEFAULT_STATIONS = ("foot_span_mid", "mid", "tip")
DERIVED_NAMES = ("A", "foot_span_mid", "tip_span_mid", "mid", "tip")


@dataclass(frozen=True)
class BoomPoint:
    """A plotted point: the station asked for, and the mesh node (1-based) that shows it."""

    station: str  # as given in the config, e.g. 'tip' or '9.75'
    station_m: float  # s of the station asked for
    node: int  # 1-based node number (node 1 = A0)
    node_m: float  # s of that node


def named_stations_m(length_m: float, bracket_station_m: float,
                     stations: Sequence[tuple[str, float]]) -> dict[str, float]:
    """Every name a plotted station may use -> its s in m (boom.stations names first)."""
    out = {name: float(s) for name, s in stations if name}
    out.update(A=bracket_station_m, foot_span_mid=0.5 * bracket_station_m,
               tip_span_mid=0.5 * (bracket_station_m + length_m), mid=0.5 * length_m,
               tip=length_m)
    return out


def station_m(spec, names_m: dict[str, float]) -> float:
    """s of one station spec (a number in m or a name); KeyError for an unknown name."""
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        return float(spec)
    return names_m[str(spec)]


def nearest_node(node_s_m: np.ndarray, s_m: float) -> int:
    """0-based index of the node nearest to s (the first one on a tie)."""
    import numpy as np

    return int(np.argmin(np.abs(np.asarray(node_s_m, float) - s_m)))


def boom_points(specs, names_m: dict[str, float], node_s_m) -> list[BoomPoint]:
    """The plotted points of the specs on a mesh; a node asked for twice is shown once."""
    import numpy as np

    out: list[BoomPoint] = []
    node_s_m = np.asarray(node_s_m, float)
    for spec in specs:
        s = station_m(spec, names_m)
        j = nearest_node(node_s_m, s)
        if all(p.node != j + 1 for p in out):
            out.append(BoomPoint(f"{spec:g}" if isinstance(spec, float) else str(spec), s, j + 1,
                                 float(node_s_m[j])))
    return out


def deflection_column(node: int, node_m: float) -> str:
    """History column of the transverse deflection of a node, e.g. ``defl_node13_s19.50m_m``:
    node number (1 = A0), its station s in m (2 decimals), unit m."""
    return f"defl_node{node}_s{node_m:.2f}m_m"
