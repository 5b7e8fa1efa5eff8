"""``range_diagram.png`` (docs/lift_planning.md §5): the manufacturer's range diagram, hook
height over radius, with the boom drawn at every chart radius and the published rated load
(``rated_chart.csv``, envelope column) written along it."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .figures import plain_text


def range_diagram_figure(cfg, chart: pd.DataFrame, motion: str | None = None,
                         provenance: dict | None = None):
    """The range diagram of one crane's chart (undeformed boom, the frame of
    :func:`~flexcrane_cli.geometry.boom_positions.boom_positions`)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ..charts.chart import rated_chart, rating_basis
    from ..charts.coverage import definition_labels
    from ..geometry.boom_positions import boom_positions
    from ..geometry.linkage import CraneGeometry
    from .chart_files import _crane_title, _provenance
    from .layout import fit_suptitle, stamp, wrap_to_width

    geo = CraneGeometry.from_config(cfg)
    table = rated_chart(chart.replace([np.inf, -np.inf], np.nan), cfg.gravity_m_s2,
                        cfg.chart.structural_limit_kN, definition_labels(cfg))
    pos = boom_positions(geo, table.radius_m.to_numpy(float))
    foot, heads = pos["foot_xy_m"], pos["head_xy_m"]
    L = geo.tip_station
    lo, hi = (math.radians(a) for a in cfg.motion.working_range_deg)
    fig = Figure(figsize=(9.0, 7.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(111)
    arc = np.linspace(lo, hi, 200)
    ax.plot(foot[0] + L * np.cos(arc), foot[1] + L * np.sin(arc), color="0.55", lw=1.0, ls="--",
            label=f"boom head over the working range ({cfg.motion.working_range_deg[0]:g}° to "
                  f"{cfg.motion.working_range_deg[1]:g}°)", gid="head_arc")
    for (x, y), r, a, t in zip(heads, table.radius_m, pos["boom_angle_deg"], table.envelope_t):
        ax.plot([foot[0], x], [foot[1], y], color="tab:blue", lw=1.2, gid=f"boom_{r:g}m")
        ax.plot([x], [y], "o", color="tab:blue", ms=3)
        text = f"{r:g} m, {a:.1f}°: " + (f"{t:.2f} t" if np.isfinite(t) else "not rated")
        k = 0.62
        ax.text(foot[0] + k * (x - foot[0]), foot[1] + k * (y - foot[1]), text, rotation=a,
                rotation_mode="anchor", ha="center", va="bottom", fontsize=7,
                transform_rotates_text=True, gid=f"rated_{r:g}m")
    ax.axhline(0.0, color="k", lw=1.0)
    ax.axvline(0.0, color="0.4", lw=0.8, ls="-.", label="slew axis")
    jacks = [geo.jack_front[0] - geo.slew_axis_x, geo.jack_rear[0] - geo.slew_axis_x]
    ax.plot(jacks, [0.0, 0.0], "^", color="k", ms=7, label="jacks (boom plane)")
    ax.plot([foot[0]], [foot[1]], "s", color="k", ms=5, label="boom foot A0")
    x_lo = min(foot[0], *jacks) - 1.5
    x_hi = max(float(np.max(foot[0] + L * np.cos(arc))), float(heads[:, 0].max())) + 1.5
    ax.set_xlim(x_lo, x_hi)
    ax.set_ylim(-1.0, max(float(np.max(foot[1] + L * np.sin(arc))), 0.0) + 2.5)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("radius from the slew axis [m]")
    ax.set_ylabel("hook height: boom head above the ground [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=2)  # frees the booms
    basis = rating_basis(cfg.chart)["text"]
    title = f"{plain_text(_crane_title(cfg, motion))}: range diagram"
    if _provenance(chart, provenance).get("rigid"):
        title += " (rigid boom)"
    fit_suptitle(fig, title, fontsize=12)
    ax.set_title(wrap_to_width(f"along each boom: radius, boom angle and the rated load "
                               f"(rated_chart.csv, envelope; {basis}); undeformed boom; hook "
                               f"height and boom angle per radius: rated_chart.csv columns "
                               f"hook_height_m, boom_angle_deg", 8.6, 8), fontsize=8)
    stamp(fig, _provenance(chart, provenance))
    return fig
