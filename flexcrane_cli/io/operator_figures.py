"""Figures of the safe-luffing-time chart and the LMI table (I/O-free: tables in, figures out)."""
from __future__ import annotations

from typing import Any, Mapping

import matplotlib
import numpy as np
import pandas as pd

from .figures import _new_figure, plain_text


def safe_luffing_figure(table: pd.DataFrame, meta: Mapping[str, Any]) -> Any:
    """Shortest safe full-range motion time [s] vs radius [m], one line per motion and load.

    Points safe at the shortest time considered are drawn at that time with ▽; points unsafe
    at every time up to the longest considered (above the static capacity) as × at the top.
    """
    fig, (ax,) = _new_figure(figsize_in=(8.0, 5.5))
    shortest, longest = meta["shortest_time_s"], meta["longest_time_s"]
    groups = list(table.groupby(["motion", "direction", "load_case"], sort=False))
    cmap = matplotlib.colormaps["tab10"]
    for k, ((motion, direction, load_case), g) in enumerate(groups):
        g = g.sort_values("radius_m")
        T = g.shortest_time_s.astype(float).to_numpy()
        color = cmap(k % 10)
        name = f"{direction}" if motion == "full" else motion
        ax.plot(g.radius_m, np.where(np.isfinite(T), T, np.nan), "o-", color=color, ms=4,
                label=f"{name}, {load_case}")
        at_floor = np.isfinite(T) & np.isclose(T, shortest)
        ax.plot(g.radius_m[at_floor], T[at_floor], "v", color=color, ms=9, mfc="none")
        unsafe = ~np.isfinite(T)
        ax.plot(g.radius_m[unsafe], np.full(unsafe.sum(), longest), "x", color=color, ms=9, mew=2)
        mono = g.non_monotone.astype(bool).to_numpy() & np.isfinite(T)
        ax.plot(g.radius_m[mono], T[mono], "s", color=color, ms=10, mfc="none")
    ax.set_yscale("log")
    finite = table.shortest_time_s.astype(float)
    top = longest if (~np.isfinite(finite)).any() else min(longest, finite.max() * 1.5)
    ax.set_ylim(shortest / 1.3, top * 1.3)
    ax.axhline(shortest, color="grey", lw=0.8, ls=":")
    if top == longest:
        ax.axhline(longest, color="grey", lw=0.8, ls=":")
    plain = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}")
    ax.yaxis.set_major_formatter(plain)
    ax.yaxis.set_minor_formatter(plain if top / shortest < 20 else matplotlib.ticker.NullFormatter())
    ax.set_xlabel("radius [m]")
    ax.set_ylabel("shortest safe full-range motion time T [s]")
    ax.legend(loc="best", fontsize=8, title="▽ safe at the fastest, × never safe, □ not monotone in T",
              title_fontsize=8)
    fig.suptitle(f"{plain_text(meta.get('crane_name', ''))}: safe luffing time (F_A ≥ {meta['margin_kN']:g} kN)\n"
                 f"shorter T = faster luffing; ramps {meta['ramp_s']:g} s", fontsize=12)
    return fig


def lmi_figure(table: pd.DataFrame, meta: Mapping[str, Any]) -> Any:
    """Cylinder pressure [bar] vs boom angle [deg]: the at-rest calibration curves (rated and
    tipping load) and the dynamic min–max band of each chart motion at the rated load."""
    fig, (ax,) = _new_figure(figsize_in=(8.0, 5.5))
    rest = table[table.motion == "rest"]
    for case, style in (("rest, tipping load", dict(color="darkred", lw=2.5)),
                        ("rest, rated load", dict(color="tab:blue", lw=2.5))):
        g = rest[rest.case == case].sort_values("theta_deg")
        ax.plot(g.theta_deg, g.pressure_bar, "o-", ms=4, label=f"at rest, {case.split(', ')[1]}", **style)
    dyn = table[table.motion != "rest"]
    cases = list(dict.fromkeys(dyn.case))
    cmap = matplotlib.colormaps["viridis"]
    for k, case in enumerate(cases):
        g = dyn[dyn.case == case].sort_values("theta_deg")
        off = (k - (len(cases) - 1) / 2) * 0.35
        color = cmap(0.85 * k / max(len(cases) - 1, 1))
        ax.errorbar(g.theta_deg + off, g.pressure_bar,
                    yerr=[g.pressure_bar - g.pressure_min_bar, g.pressure_max_bar - g.pressure_bar],
                    fmt="_", color=color, capsize=3, lw=1.2, label=f"{case}: at θ_R, min–max")
    ax.set_xlabel("boom angle θ [deg]")
    ax.set_ylabel("cylinder pressure [bar]")
    ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"{plain_text(meta.get('crane_name', ''))}: LMI table (pressure = piston force / bore area, "
                 f"d = {meta['bore_mm']:g} mm)\ndynamic band: rest value + min/max of p(t) − p_rest(θ(t)) "
                 f"over the part of the motion at θ ≥ θ_R",
                 fontsize=11)
    return fig
