"""Figures of the slewing motion (docs/slewing_motion.md): one slew's history and the slewing
chart (I/O-free: tables in, figures out)."""
from __future__ import annotations

from typing import Any, Mapping

import matplotlib
import numpy as np
import pandas as pd

from .figures import _new_figure, plain_log_ticks, plain_text
from .layout import stamp

EDGES = ("front", "left", "rear", "right")
_EDGE_COLOURS = {"front": "C0", "left": "C3", "rear": "C2", "right": "C1"}


def slew_history_figure(history: pd.DataFrame, meta: Mapping[str, Any]):
    """Three panels over time: the slew angle ψ and its rate; the load's swing (radial,
    tangential); the stabilising moment about every footprint edge (kN·m, tipping at ≤ 0)."""
    fig, axes = _new_figure(3, figsize_in=(9.0, 9.0), sharex=True)
    t = history["t_s"]
    a0, a1, a2 = axes
    a0.plot(t, history["psi_deg"], color="C0", lw=1.8, label="slew angle ψ [deg]")
    a0.set_ylabel("slew angle ψ [deg]")
    rate = a0.twinx()
    rate.plot(t, history["psi_rate_deg_s"], color="C1", lw=1.2, ls="--", label="ψ̇ [deg/s]")
    rate.set_ylabel("slew rate ψ̇ [deg/s]")
    lines = a0.get_lines() + rate.get_lines()
    a0.legend(lines, [ln.get_label() for ln in lines], loc="center right", fontsize=8)
    a1.plot(t, history["swing_radial_deg"], color="C3", lw=1.5, label="radial (+ outwards)")
    a1.plot(t, history["swing_tangential_deg"], color="C2", lw=1.5,
            label="tangential (+ ahead, in +ψ)")
    a1.axhline(0.0, color="grey", lw=0.8)
    a1.set_ylabel("load swing [deg]")
    a1.legend(loc="upper right", fontsize=8)
    for name in EDGES:
        col = f"margin_{name}_Nm"
        if col in history:
            a2.plot(t, history[col] / 1e3, color=_EDGE_COLOURS[name], lw=1.5, label=f"{name} edge")
    a2.axhline(0.0, color="black", lw=1.0)
    values = np.concatenate([history[f"margin_{n}_Nm"].to_numpy() / 1e3 for n in EDGES])
    bottom = min(1.1 * values.min(), -0.08 * np.abs(values).max())
    a2.axhspan(bottom, 0.0, color="red", alpha=0.12, label="tips (≤ 0)")
    a2.set_ylim(bottom, 1.05 * max(values.max(), 0.0))
    a2.set_ylabel("stabilising moment [kN·m]")
    a2.set_xlabel("time t [s]")
    a2.legend(loc="upper right", fontsize=8, ncol=3)
    title = (f"{plain_text(meta.get('crane_name', ''))}: slew {meta['slew_from_deg']:g}° → "
             f"{meta['slew_to_deg']:g}° in {meta['slew_time_s']:g} s, then at rest")
    sub = (f"R = {meta['radius_m']:g} m (θ = {meta['theta_deg']:.1f}°), hook load "
           f"{meta['load_kN']:g} kN, {'rigid' if meta.get('rigid') else 'flexible'} boom")
    fig.suptitle(f"{title}\n{sub}", fontsize=12)
    stamp(fig, meta)
    return fig


def slew_chart_figure(df: pd.DataFrame, crane_name: str, rating_note: str,
                      meta: Mapping[str, Any] | None = None):
    """Top: the dynamic tipping load of each slew time and the static ones over the slew range
    and 360° vs radius (log axis), with the rated load of the lowest. Bottom: the dynamic ones
    as a fraction of the static value over the slew range. ``meta``: the provenance stamp's
    (:func:`~flexcrane_cli.io.layout.stamp`)."""
    fig, (ax, ratio) = _new_figure(2, figsize_in=(9.0, 8.0), sharex=True,
                                   gridspec_kw=dict(height_ratios=[2.2, 1.0]))
    d = df.replace([np.inf, -np.inf], np.nan)
    lo, hi = float(d.slew_from_deg.iloc[0]), float(d.slew_to_deg.iloc[0])
    rng = d[d.curve == "static_slew_range"]
    ax.plot(rng.radius_m, rng.tipping_load_kN, "s-", color="black", lw=2.5, ms=4,
            label=f"static, at rest anywhere in {lo:g}°…{hi:g}°")
    full = d[d.curve == "static_360"]
    ax.plot(full.radius_m, full.tipping_load_kN, ":", color="grey", lw=2.0,
            label="static, 360°")
    dyn = d[d.curve == "dynamic"]
    times = sorted(dyn.slew_time_s.dropna().unique(), reverse=True)
    cmap = matplotlib.colormaps["plasma"]
    for k, T in enumerate(times):
        g = dyn[np.isclose(dyn.slew_time_s, T)]
        colour = cmap(0.15 + 0.6 * k / max(len(times) - 1, 1))
        boom = str(g.boom.iloc[0]) if "boom" in g else ""
        ax.plot(g.radius_m, g.tipping_load_kN, "o-", color=colour, lw=1.6, ms=4,
                label=f"slew {lo:g}° → {hi:g}° in {T:g} s ({boom} boom)")
        ratio.plot(g.radius_m, 100 * g.ratio_to_static, "o-", color=colour, lw=1.6, ms=4,
                   label=f"{T:g} s")
        flagged = g[~g.validity.astype(str).isin(["ok", "", "nan"])]
        if len(flagged):
            ax.plot(flagged.radius_m, flagged.tipping_load_kN, "o", ms=10, mfc="none",
                    color=colour, mew=1.4)
    lowest = d[d.curve.isin(["static_slew_range", "dynamic"])].groupby("radius_m").rated_load_kN.min()
    ax.plot(lowest.index, lowest.values, "--", color="tab:blue", lw=1.8,
            label="rated, the lowest of these")
    if (dyn.validity.astype(str).isin(["ok", "", "nan"]) == False).any():  # noqa: E712
        ax.plot([], [], "o", ms=10, mfc="none", color="grey",
                label="ringed: model-validity flag (e.g. swing > validity.max_swing_deg)")
    ax.set_yscale("log")
    vals = d[["tipping_load_kN", "rated_load_kN"]].to_numpy(float).ravel()
    vals = vals[np.isfinite(vals) & (vals > 0)]
    if len(vals):
        ax.set_ylim(vals.min() / 1.3, vals.max() * 1.3)
        plain_log_ticks(ax.yaxis, *ax.get_ylim())
    ax.set_ylabel("hook load [kN]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ratio.axhline(100.0, color="black", lw=1.0)
    ratio.set_ylabel("dynamic / static [%]")
    ratio.set_xlabel("radius from the slew axis R [m]")
    ratio.legend(fontsize=8, title="slew time", title_fontsize=8, loc="lower right")
    fig.suptitle(f"{plain_text(crane_name)}: tipping load while slewing with the load swinging\n{rating_note}",
                 fontsize=12)
    stamp(fig, meta or {})
    return fig
