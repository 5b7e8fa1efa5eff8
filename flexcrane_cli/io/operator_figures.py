"""Figures of the safe-luffing-time chart and the LMI table (I/O-free: tables in, figures out)."""
from __future__ import annotations

from typing import Any, Mapping

import matplotlib
import numpy as np
import pandas as pd

from .figures import _FLAG_STYLE, _OTHER_FLAG_STYLE, _new_figure, plain_text
from .layout import fit_suptitle, stamp

#: Validity entries of the safe-luffing table that are not model-validity flags.
_NOT_FLAGS = ("ok", "", "nan", "no safe time found")


def safe_luffing_figure(table: pd.DataFrame, meta: Mapping[str, Any]) -> Any:
    """Shortest safe full-range motion time [s] vs radius [m], one line per motion and load.

    Points safe at the shortest time considered are drawn at that time with ▽; points unsafe
    at every time up to the longest considered (above the static capacity) as × at the top;
    points whose run at the reported time is outside the model's validity (``validity``:
    large_deflection, large_swing, slack_rope, buckling) with that flag's open symbol, as on
    the load chart.
    """
    fig, (ax,) = _new_figure(figsize_in=(8.0, 5.5))
    shortest, longest = meta["shortest_time_s"], meta["longest_time_s"]
    groups = list(table.groupby(["motion", "direction", "load_case"], sort=False))
    flagged: dict[str, list] = {}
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
        validity = g["validity"].astype(str).to_numpy() if "validity" in g else np.array([])
        for k_flag, v in enumerate(validity):
            if v in _NOT_FLAGS or not np.isfinite(T[k_flag]):
                continue
            for flag in v.split("+"):
                flagged.setdefault(flag, []).append((float(g.radius_m.iloc[k_flag]), T[k_flag]))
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
    for flag, pts in sorted(flagged.items()):
        style = dict(_FLAG_STYLE.get(flag, _OTHER_FLAG_STYLE))
        ax.plot([p[0] for p in pts], [p[1] for p in pts], ls="none", mfc="none", mew=1.6,
                zorder=6, gid=f"flag_{flag}", label=f"flagged: {flag}", **style)
    ax.set_xlabel("radius [m]")
    ax.set_ylabel("shortest safe full-range motion time T [s]")
    ax.legend(loc="best", fontsize=8, title="▽ safe at the fastest, × never safe, □ not monotone in T",
              title_fontsize=8)
    fit_suptitle(fig, f"{plain_text(meta.get('crane_name', ''))}: safe luffing time (F_A ≥ {meta['margin_kN']:g} kN)"
                      + (" (rigid boom)" if meta.get("rigid") else "")
                      + f"\nshorter T = faster luffing; ramps {meta['ramp_s']:g} s")
    stamp(fig, meta)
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
    fit_suptitle(fig, f"{plain_text(meta.get('crane_name', ''))}: LMI table (pressure = piston force / bore area, "
                      f"d = {meta['bore_mm']:g} mm)" + (" (rigid boom)" if meta.get("rigid") else "")
                      + "\ndynamic band: rest value + min/max of p(t) − p_rest(θ(t)) over the part of "
                      "the motion at θ ≥ θ_R", fontsize=11)
    stamp(fig, meta)
    return fig
