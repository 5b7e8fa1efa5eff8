"""``outrigger_loads.png`` (docs/lift_planning.md §1, §2): the largest pad force per radius and
sector, and the four pad forces over the slew angle at rest; the bearing pressure when the
config gives the pads' size. The table itself is :mod:`~flexcrane_cli.charts.outrigger_table`."""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import pandas as pd

from .figures import plain_text

#: The columns of outrigger_loads.csv the report shows (its envelope rows).
REPORT_COLUMNS = ("sector", "radius_m", "load_kN", "load_basis", "max_pad_force_kN", "max_pad",
                  "psi_at_max_deg", "min_pad_force_kN", "max_pressure_kPa", "allowed_pressure_kPa",
                  "required_mat_side_m", "ground", "status", "governing_curve")
_PAD_STYLE = {"front_right": "-", "front_left": "--", "rear_left": "-.", "rear_right": ":"}


def outrigger_figure(df: pd.DataFrame, meta: Mapping[str, Any]):
    """Left: per sector the largest pad force over its slew angles at the chart's rated load,
    at rest (open markers, dashed) and over every curve (the envelope, filled markers); a
    sector where the load tips has no point there (named in the notes). Right: the four pad
    forces over ψ at rest at ``meta['psi_radius_m']`` (``meta['psi_forces_kN']``: (npsi, 4)
    over ``meta['psi_deg']``), the slew angles where the crane tips shaded. ``meta``:
    ``crane_name``, ``notes`` (lines), optional ``allowed_force_kN`` (allowed pressure × the
    smallest bearing area), and the provenance stamp's keys."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ..model.pads import PAD_NAMES
    from .layout import fit_suptitle, stamp, text_height_in, wrap_to_width

    width_in = 12.0
    notes = wrap_to_width("\n".join(meta.get("notes") or []), width_in - 1.2, 8)
    fig = Figure(figsize=(width_in, 5.2 + text_height_in(notes, 8)), layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(2, 2, height_ratios=[5.0, max(text_height_in(notes, 8), 0.1)])
    ax1, ax2 = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    ax_notes = fig.add_subplot(grid[1, :])
    ax_notes.set_axis_off()
    ax_notes.text(0.0, 1.0, notes, fontsize=8, va="top", ha="left", transform=ax_notes.transAxes,
                  gid="outrigger_notes")
    tips_shown = False
    for k, (name, d) in enumerate(df[df.curve.isin(["static", "envelope"])].groupby("sector", sort=False)):
        env = d[d.curve == "envelope"].sort_values("radius_m")
        st = d[d.curve == "static"].sort_values("radius_m")
        lo, hi = env.slew_from_deg.iloc[0], env.slew_to_deg.iloc[0]
        span = f"{lo:.0f}°" if lo == hi else f"{lo:.0f}° to {hi:.0f}°"
        lw = max(1.0, 3.2 - 0.55 * k)  # later sectors thinner: coinciding ones stay visible
        line, = ax1.plot(env.radius_m, env.max_pad_force_kN.astype(float), marker="o", lw=lw,
                         ms=2 + lw, label=f"{name} ({span})", gid=f"pad_envelope_{name}")
        ax1.plot(st.radius_m, st.max_pad_force_kN.astype(float), marker="o", mfc="none", ls="--",
                 lw=1.0, color=line.get_color(), gid=f"pad_static_{name}")
        bad = env[env.status != "ok"]
        if len(bad):
            ax1.plot(bad.radius_m, bad.max_pad_force_kN.astype(float), "x", color="tab:red",
                     ms=9, mew=2, zorder=5, gid=f"pad_tips_{name}")
            tips_shown = True
    from matplotlib.lines import Line2D

    style = [Line2D([], [], color="0.3", marker="o", lw=1.5, label="all curves (rest and motions)"),
             Line2D([], [], color="0.3", marker="o", mfc="none", ls="--", lw=1.0, label="at rest")]
    if tips_shown:
        style.append(Line2D([], [], color="tab:red", marker="x", ls="none", ms=8, mew=2,
                            label="a motion tips the crane there (notes)"))
    if meta.get("allowed_force_kN"):
        ax1.axhline(meta["allowed_force_kN"], color="k", lw=1.2, ls=":",
                    label=f"allowed pressure × bearing area ({meta['allowed_force_kN']:.0f} kN)")
    area = meta.get("bearing_area_m2")
    if area:  # the same bearing area under every pad: its pressure on the right
        sec = ax1.secondary_yaxis("right", functions=(lambda kN: kN / area, lambda kPa: kPa * area))
        sec.set_ylabel(f"pressure under a {area:g} m² pad [kPa]")
    ax1.set_xlabel("radius from the slew axis R [m]")
    ax1.set_ylabel("largest pad force [kN]")
    ax1.set_ylim(bottom=0)
    ax1.grid(True, alpha=0.3)
    ax1.legend(handles=ax1.get_legend_handles_labels()[0] + style, fontsize=7, loc="lower left",
               ncols=2)
    ax1.set_title("largest pad force over the sector, at the chart's rated load", fontsize=10)
    psi = np.asarray(meta.get("psi_deg", []), float)
    F = np.asarray(meta.get("psi_forces_kN", np.zeros((0, 4))), float)
    if len(psi):
        for i, name in enumerate(PAD_NAMES):
            ax2.plot(psi, F[:, i], _PAD_STYLE[name], lw=1.5, label=name.replace("_", " "),
                     gid=f"pad_psi_{name}")
        tips = ~np.isfinite(F).all(1)
        if tips.any():
            ax2.fill_between(psi, 0, 1, where=tips, transform=ax2.get_xaxis_transform(),
                             color="tab:red", alpha=0.15, label="tips (no pad forces)")
        for name, (lo, hi) in (meta.get("sector_edges_deg") or {}).items():
            ax2.axvline(lo % 360, color="0.6", lw=0.6)
            ax2.text(((lo + hi) / 2) % 360, 1.0, name, transform=ax2.get_xaxis_transform(),
                     ha="center", va="bottom", fontsize=7, color="0.3")
        ax2.set_xlim(0, 360)
        ax2.set_xticks(np.arange(0, 361, 45))
        ax2.set_ylim(bottom=0)
    ax2.set_xlabel("slew angle ψ [deg] (0: boom over the front, positive to the left)")
    ax2.set_ylabel("pad force at rest [kN]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=7, loc="upper right")
    ax2.set_title(f"the four pads at rest, R = {meta.get('psi_radius_m', float('nan')):g} m, "
                  f"{meta.get('psi_load_kN', float('nan')):.1f} kN", fontsize=10, pad=14)
    title = f"{plain_text(meta.get('crane_name', ''))}: outrigger pad forces"
    if meta.get("rigid"):
        title += " (rigid boom)"
    fit_suptitle(fig, title)
    stamp(fig, meta)
    return fig
