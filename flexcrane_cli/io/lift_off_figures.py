"""Figures of ``crane-chart simulate --motion lift_off`` (docs/load_cases.md §3): the rope force
and the rear-jack reaction of one lift-off, and the lift-off chart with the dynamic factor φ
beside EN 13001-2's φ2. Pure functions of the tables: nothing is written here."""
from __future__ import annotations

import numpy as np
import pandas as pd
from .figures import plain_text
from .layout import stamp


_EN_STYLES = ((0, (1, 1)), (0, (3, 2)), (0, (6, 2)), (0, (8, 2, 1, 2)))


def _figure(size):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size)
    FigureCanvasAgg(fig)
    return fig


def lift_off_history_figure(history: pd.DataFrame, meta: dict):
    """Rope force over the load's weight and F_A over time; the lift-off time and W marked."""
    fig = _figure((10, 6.5))
    ax1, ax2 = fig.add_subplot(211), fig.add_subplot(212, sharex=None)
    W = meta["load_kN"] * 1e3
    t = history.t_s.to_numpy()
    ax1.plot(t, history.rope_force_N / W, lw=1.5, label="rope force / W")
    ax1.axhline(1.0, color="k", lw=0.8, ls=":", label="W (the load's weight)")
    phi = meta.get("phi")
    if phi is not None:
        ax1.axhline(phi, color="C3", lw=0.8, ls="--", label=f"φ = max / W = {phi:.3f}")
    for (k, v), ls in zip((meta.get("en_phi2") or {}).items(), _EN_STYLES):
        ax1.axhline(v, color="0.55", lw=0.8, ls=ls, label=f"EN 13001-2 φ2, {k}: {v:.3g}")
    lift = meta.get("lift_time_s")
    for ax in (ax1, ax2):
        if lift is not None and np.isfinite(lift):
            ax.axvline(lift, color="C2", lw=0.8, ls="--")
        ax.grid(True, alpha=0.3)
    if lift is not None and np.isfinite(lift):
        ax1.annotate(" load leaves the ground", (lift, 0.05), fontsize=8, color="C2",
                     xycoords=("data", "axes fraction"))
    ax1.set_ylabel("rope force / W (-)")
    ax1.legend(loc="center right", fontsize=7)
    ax2.plot(t, history.F_A_N / 1e3, color="C1", lw=1.2, label="F_A (eq. 21)")
    ax2.axhline(0.0, color="C3", lw=0.8, label="tipping (F_A = 0)")
    ax2.set_ylabel("rear-jack reaction F_A (kN)")
    ax2.set_xlabel("time t (s) from the rope becoming taut")
    ax2.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{plain_text(meta['crane_name'])}: lifting {meta['load_kN']:g} kN off the ground at "
                 f"R = {meta['radius_m']:g} m, hook speed {meta['hook_speed_m_s']:g} m/s"
                 f"{' (rigid boom)' if meta.get('rigid') else ''}", fontsize=11)
    strip = stamp(fig, meta) / fig.get_size_inches()[1]
    fig.tight_layout(rect=(0, strip, 1, 0.96))
    return fig


def lift_off_chart_figure(chart: pd.DataFrame, phi: pd.DataFrame, meta: dict):
    """Left: static and lift-off tipping loads and the rated lift-off load over the radius;
    right: φ over the radius per load, with EN 13001-2's φ2 of the hoisting classes."""
    fig = _figure((12, 5.2))
    ax1, ax2 = fig.add_subplot(121), fig.add_subplot(122)
    c = chart.replace([np.inf, -np.inf], np.nan)
    ax1.plot(c.radius_m, c.static_tipping_load_kN, "k-s", ms=3, lw=2, label="static (rigid, closed form)")
    ax1.plot(c.radius_m, c.static_sagged_tipping_load_kN, "k--", lw=1, label="static, boom sagged")
    ax1.plot(c.radius_m, c.lift_off_tipping_load_kN, "C3-o", ms=3, lw=2, label="lifting off")
    ax1.plot(c.radius_m, c.rated_load_kN, "C0-", lw=1.5, label=meta.get("rated_label", "rated"))
    ax1.set_yscale("log")
    ax1.set_xlabel("radius R (m)")
    ax1.set_ylabel("hook load (kN)")
    ax1.set_title("tipping load while lifting off", fontsize=10)
    ax1.legend(fontsize=8)
    for frac, d in phi.groupby(np.round(phi.load_kN / phi.groupby("radius_m").load_kN.transform("max"), 3)):
        ax2.plot(d.radius_m, d.phi, "o-", ms=3, label=f"model, {frac:g} × the static rated load")
    ax2.plot(phi.radius_m.drop_duplicates(),
             phi.groupby("radius_m").phi_series.max().to_numpy(), "k:", lw=1,
             label="rope + tip in series, quasi-static (smallest load)")
    for k, ls in zip(("HC1", "HC2", "HC3", "HC4"), _EN_STYLES):
        col = f"phi2_{k}"
        if col in phi:
            v = float(phi[col].iloc[0])
            ax2.axhline(v, color="0.55", lw=0.8, ls=ls, label=f"EN 13001-2 φ2, {k}: {v:.3g}")
    ax2.set_xlabel("radius R (m)")
    ax2.set_ylabel("dynamic factor φ = max rope force / W")
    ax2.set_title(f"lifting off at v_h = {meta['hook_speed_m_s']:g} m/s", fontsize=10)
    ax2.legend(fontsize=7)
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"{plain_text(meta['crane_name'])}: lifting the load off the ground"
                 f"{' (rigid boom)' if meta.get('rigid') else ''}", fontsize=11)
    strip = stamp(fig, meta) / fig.get_size_inches()[1]
    fig.tight_layout(rect=(0, strip, 1, 0.95))
    return fig
