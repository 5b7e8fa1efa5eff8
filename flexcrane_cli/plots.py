"""Matplotlib figures of one simulation history and of the load chart.

Uses the object API (``Figure`` + ``FigureCanvasAgg``), never pyplot, so no
global figure state is kept; every function returns a new ``Figure``.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from scipy import signal as sp_signal  # noqa: E402

__all__ = [
    "amplitude_spectrum",
    "first_tipping_angle_deg",
    "piston_force_figure",
    "deflection_figure",
    "tip_response_figure",
    "tipping_figure",
    "load_chart_figure",
    "history_figures",
    "HISTORY_FIGURE_NAMES",
]

HISTORY_FIGURE_NAMES = ("piston_force.png", "deflections.png", "tip_response.png", "tipping.png")

_N_PER_KN = 1e3
_MM_PER_M = 1e3
_FFT_MAX_HZ = 10.0
_CURVES = ("static", "dynamic", "envelope", "manufacturer")


# ---------------------------------------------------------------------------
# pure helpers
# ---------------------------------------------------------------------------


def amplitude_spectrum(
    t_s: Sequence[float],
    signal: Sequence[float],
    detrend: str = "linear",
    window: str | None = "hann",
) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of a uniformly sampled signal.

    The signal is detrended (``'linear'`` or ``'mean'``), multiplied by
    ``window`` (any scipy window name; ``None``/``'boxcar'`` for none) and
    scaled by the window's coherent gain, so a sinusoid of amplitude A that
    falls on a frequency bin shows amplitude A (same units as ``signal``).
    Returns ``(freq_Hz, amplitude)`` from 0 Hz up to Nyquist.
    """
    t = np.asarray(t_s, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.ndim != 1 or t.shape != x.shape:
        raise ValueError("t_s and signal must be 1-D arrays of equal length")
    n = t.size
    if n < 4:
        raise ValueError(f"need at least 4 samples for a spectrum, got {n}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise ValueError("t_s and signal must be finite")
    dt_s = (t[-1] - t[0]) / (n - 1)
    if dt_s <= 0 or not np.allclose(np.diff(t), dt_s, rtol=1e-6, atol=0.0):
        raise ValueError("time steps must be uniform and increasing")
    if detrend not in ("linear", "mean"):
        raise ValueError(f"detrend must be 'linear' or 'mean', got {detrend!r}")

    x = sp_signal.detrend(x, type="constant" if detrend == "mean" else "linear")
    w = np.ones(n) if window in (None, "boxcar") else sp_signal.get_window(window, n, fftbins=True)

    amplitude = np.abs(np.fft.rfft(x * w)) / w.sum()
    # fold negative frequencies in, except DC and (even n) the Nyquist bin
    amplitude[1:] *= 2.0
    if n % 2 == 0:
        amplitude[-1] /= 2.0
    freq_Hz = np.fft.rfftfreq(n, d=dt_s)
    return freq_Hz, amplitude


def first_tipping_angle_deg(theta_deg: Sequence[float], F_A_N: Sequence[float]) -> float | None:
    """Boom angle where the support force F_A first reaches zero, else None.

    Interpolates linearly between the last positive and first non-positive
    sample; returns the first angle if F_A starts non-positive.
    """
    theta = np.asarray(theta_deg, dtype=float)
    force = np.asarray(F_A_N, dtype=float)
    hits = np.flatnonzero(force <= 0.0)
    if hits.size == 0:
        return None
    i = int(hits[0])
    if i == 0:
        return float(theta[0])
    f0, f1 = force[i - 1], force[i]
    frac = f0 / (f0 - f1)  # f0 > 0 >= f1
    return float(theta[i - 1] + frac * (theta[i] - theta[i - 1]))


def _require_columns(df: pd.DataFrame, columns: Sequence[str], what: str) -> None:
    """Raise ValueError naming the first missing column."""
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise ValueError(f"{what} lacks column(s): {', '.join(missing)}")


def _deflection_column(node: int) -> str:
    """History column holding the transverse deflection of ``node`` [m]."""
    return f"defl_node{node}_m"


def _run_label(meta: Mapping[str, Any]) -> str:
    """One-line description of a run, e.g. 'Crane X, 100 kN, luffing up in 10 s, flexible boom'."""
    parts = []
    if meta.get("crane_name"):
        parts.append(str(meta["crane_name"]))
    if meta.get("load_kN") is not None:
        parts.append(f"{float(meta['load_kN']):g} kN")
    direction = meta.get("direction")
    motion_time_s = meta.get("motion_time_s")
    if direction and motion_time_s is not None:
        parts.append(f"luffing {direction} in {float(motion_time_s):g} s")
    elif direction:
        parts.append(f"luffing {direction}")
    if "rigid" in meta:
        parts.append("rigid boom" if meta["rigid"] else "flexible boom")
    return ", ".join(parts)


def _new_figure(nrows: int = 1, figsize_in: tuple[float, float] = (8.0, 5.0), **subplot_kw: Any) -> tuple[Figure, list[Axes]]:
    """A new Agg-backed figure with ``nrows`` stacked axes."""
    fig = Figure(figsize=figsize_in, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, 1, squeeze=False, **subplot_kw)[:, 0]
    for ax in axes:
        ax.grid(True, alpha=0.4)
    return fig, list(axes)


def _set_titles(fig: Figure, what: str, meta: Mapping[str, Any]) -> None:
    """Figure title: what is shown, plus the run description on a second line."""
    label = _run_label(meta)
    fig.suptitle(f"{what}\n{label}" if label else what, fontsize=12)


# ---------------------------------------------------------------------------
# history figures
# ---------------------------------------------------------------------------


def piston_force_figure(history: pd.DataFrame, meta: Mapping[str, Any]) -> Figure:
    """Luffing-cylinder piston force [kN] vs boom angle θ [deg]."""
    _require_columns(history, ("theta_deg", "piston_force_N"), "history")
    fig, (ax,) = _new_figure()
    ax.plot(history["theta_deg"], history["piston_force_N"] / _N_PER_KN, color="C0", lw=1.5)
    ax.set_xlabel("boom angle θ [deg]")
    ax.set_ylabel("piston force [kN]")
    _set_titles(fig, "Piston force of the luffing cylinder", meta)
    return fig


def _split_small_nodes(history: pd.DataFrame, nodes: Sequence[int], small_ratio: float) -> tuple[list[int], list[int]]:
    """Split nodes into (large, small) by peak |deflection| relative to the largest."""
    peak_m = {n: float(np.nanmax(np.abs(history[_deflection_column(n)]), initial=0.0)) for n in nodes}
    largest_m = max(peak_m.values(), default=0.0)
    if largest_m <= 0.0:
        return list(nodes), []
    small = [n for n in nodes if peak_m[n] < small_ratio * largest_m]
    large = [n for n in nodes if n not in small]
    return large, small


def deflection_figure(
    history: pd.DataFrame,
    meta: Mapping[str, Any],
    nodes: Sequence[int] = (3, 8, 13),
    small_ratio: float = 0.05,
) -> Figure:
    """Transverse node deflections [mm] vs boom angle θ [deg].

    Nodes whose peak deflection is below ``small_ratio`` of the largest one
    (e.g. node 3 near the boom foot) get their own lower subplot with its own
    scale, so they stay visible.
    """
    if not nodes:
        raise ValueError("nodes must not be empty")
    _require_columns(history, ["theta_deg", *(_deflection_column(n) for n in nodes)], "history")
    large, small = _split_small_nodes(history, nodes, small_ratio)
    groups = [g for g in (large, small) if g]
    fig, axes = _new_figure(len(groups), (8.0, 5.0 if len(groups) == 1 else 7.0), sharex=True)

    theta_deg = history["theta_deg"]
    for ax, group in zip(axes, groups):
        for node in group:
            color = f"C{list(nodes).index(node) % 10}"  # same colour per node everywhere
            ax.plot(theta_deg, history[_deflection_column(node)] * _MM_PER_M, color=color, lw=1.3, label=f"node {node}")
        ax.set_ylabel("deflection [mm]")
        if len(nodes) > 1:
            ax.legend(loc="best")
    if len(groups) == 2:
        axes[1].set_title("small deflections (own scale)", fontsize=10)
    axes[-1].set_xlabel("boom angle θ [deg]")
    _set_titles(fig, "Transverse boom deflections", meta)
    return fig


def tip_response_figure(history: pd.DataFrame, meta: Mapping[str, Any], node: int = 13) -> Figure:
    """(a) deflection of ``node`` [mm] vs time [s]; (b) its amplitude spectrum, 0–10 Hz."""
    column = _deflection_column(node)
    _require_columns(history, ("t_s", column), "history")
    t_s = history["t_s"].to_numpy(dtype=float)
    defl_mm = history[column].to_numpy(dtype=float) * _MM_PER_M
    freq_Hz, amp_mm = amplitude_spectrum(t_s, defl_mm)

    fig, (ax_t, ax_f) = _new_figure(2, (8.0, 7.0))
    ax_t.plot(t_s, defl_mm, color="C0", lw=1.2)
    ax_t.set_xlabel("time t [s]")
    ax_t.set_ylabel("deflection [mm]")
    ax_t.set_title(f"(a) deflection of node {node}", fontsize=10)

    ax_f.plot(freq_Hz, amp_mm, color="C1", lw=1.2, gid="spectrum")
    ax_f.set_xlim(0.0, min(_FFT_MAX_HZ, float(freq_Hz[-1])))
    ax_f.set_xlabel("frequency [Hz]")
    ax_f.set_ylabel("amplitude [mm]")
    ax_f.set_title("(b) amplitude spectrum (linear trend removed)", fontsize=10)
    _mark_spectrum_peak(ax_f, freq_Hz, amp_mm)
    _set_titles(fig, f"Response of node {node}", meta)
    return fig


def _mark_spectrum_peak(ax: Axes, freq_Hz: np.ndarray, amp: np.ndarray) -> None:
    """Annotate the highest non-DC peak inside the plotted frequency range."""
    in_range = (freq_Hz > 0.0) & (freq_Hz <= _FFT_MAX_HZ)
    if not np.any(in_range) or not np.any(amp[in_range] > 0.0):
        return
    i = np.flatnonzero(in_range)[np.argmax(amp[in_range])]
    ax.annotate(
        f"peak {freq_Hz[i]:.2f} Hz",
        xy=(freq_Hz[i], amp[i]),
        xytext=(8, -4),
        textcoords="offset points",
        fontsize=9,
    )


def tipping_figure(history: pd.DataFrame, meta: Mapping[str, Any]) -> Figure:
    """Support force F_A [kN] vs boom angle θ with the tipping region F_A ≤ 0 shaded."""
    _require_columns(history, ("theta_deg", "F_A_N"), "history")
    theta_deg = history["theta_deg"].to_numpy(dtype=float)
    F_A_kN = history["F_A_N"].to_numpy(dtype=float) / _N_PER_KN

    fig, (ax,) = _new_figure()
    ax.plot(theta_deg, F_A_kN, color="C0", lw=1.5, label="F_A")
    ax.axhline(0.0, color="black", lw=1.0)

    # y range always includes some of the negative (tipping) half-plane
    y_lo = min(float(np.nanmin(F_A_kN)), 0.0)
    y_hi = max(float(np.nanmax(F_A_kN)), 0.0)
    pad = 0.08 * ((y_hi - y_lo) or 1.0)
    ax.set_ylim(y_lo - pad, y_hi + pad)
    ax.axhspan(y_lo - pad, 0.0, color="red", alpha=0.12, label="tipping region (F_A ≤ 0)")

    tip_deg = first_tipping_angle_deg(theta_deg, F_A_kN)
    if tip_deg is not None:
        ax.plot([tip_deg], [0.0], "x", color="red", ms=10, mew=2, label=f"tips at θ = {tip_deg:.1f}°")

    ax.set_xlabel("boom angle θ [deg]")
    ax.set_ylabel("support force F_A [kN]")
    ax.legend(loc="best")
    _set_titles(fig, "Front support force (tipping criterion)", meta)
    return fig


def history_figures(history: pd.DataFrame, meta: Mapping[str, Any]) -> dict[str, Figure]:
    """All figures of one simulation, keyed by PNG file name."""
    return {
        "piston_force.png": piston_force_figure(history, meta),
        "deflections.png": deflection_figure(history, meta),
        "tip_response.png": tip_response_figure(history, meta),
        "tipping.png": tipping_figure(history, meta),
    }


# ---------------------------------------------------------------------------
# load chart
# ---------------------------------------------------------------------------


def _dynamic_label(direction: str, motion_time_s: float) -> str:
    """Legend label of a dynamic curve, e.g. 'dynamic 10 s up'."""
    return f"dynamic {motion_time_s:g} s {direction}".rstrip()


def load_chart_figure(chart: pd.DataFrame, meta: Mapping[str, Any]) -> Figure:
    """Capacity [kN] vs radius [m]: static, dynamic, envelope, rated and manufacturer curves."""
    _require_columns(
        chart, ("curve", "direction", "motion_time_s", "radius_m", "tipping_load_kN", "rated_load_kN"), "chart"
    )
    unknown = sorted(set(chart["curve"]) - set(_CURVES))
    if unknown:
        raise ValueError(f"chart has unknown curve(s): {', '.join(map(str, unknown))}")

    chart = chart.sort_values("radius_m", kind="stable")
    fig, (ax,) = _new_figure(figsize_in=(8.0, 5.5))

    static = chart[chart["curve"] == "static"]
    if not static.empty:
        ax.plot(static["radius_m"], static["tipping_load_kN"], color="black", lw=3.0, label="static", zorder=2)

    dynamic = chart[chart["curve"] == "dynamic"]
    times_s = sorted(dynamic["motion_time_s"].dropna().unique())
    cmap = matplotlib.colormaps["viridis"]
    for (direction, time_s), group in dynamic.groupby(["direction", "motion_time_s"], sort=True):
        shade = times_s.index(time_s) / max(len(times_s) - 1, 1)
        ax.plot(
            group["radius_m"],
            group["tipping_load_kN"],
            color=cmap(0.85 * shade),
            ls="-" if direction != "down" else "-.",
            lw=1.5,
            label=_dynamic_label(str(direction), float(time_s)),
            zorder=3,
        )

    envelope = chart[chart["curve"] == "envelope"]
    if not envelope.empty:
        ax.plot(envelope["radius_m"], envelope["tipping_load_kN"], color="darkred", ls="--", lw=2.0, label="envelope", zorder=4)
        rated = envelope.dropna(subset=["rated_load_kN"])
        if not rated.empty:
            ax.plot(rated["radius_m"], rated["rated_load_kN"], color="tab:blue", lw=2.0, label="rated (envelope / factor)", zorder=4)

    maker = chart[chart["curve"] == "manufacturer"]
    if not maker.empty:
        column, label = "tipping_load_kN", "manufacturer"
        if maker["tipping_load_kN"].isna().all():
            column, label = "rated_load_kN", "manufacturer (rated)"
        ax.plot(maker["radius_m"], maker[column], "s", color="tab:orange", ms=6, mfc="none", mew=1.5, label=label, zorder=5)

    ax.set_xlabel("radius [m]")
    ax.set_ylabel("capacity [kN]")
    values = pd.concat([chart["tipping_load_kN"], chart["rated_load_kN"]]).astype(float)
    values = values[np.isfinite(values) & (values > 0)]
    if not values.empty and values.max() / values.min() > 8:
        # small-radius capacities are an order of magnitude above the long-radius ones:
        # a log axis keeps the working range readable
        ax.set_yscale("log")
        ax.set_ylim(values.min() / 1.3, values.max() * 1.3)
        lo, hi = ax.get_ylim()
        ticks = [v * 10**k for k in range(-1, 5) for v in (1, 2, 3, 5) if lo <= v * 10**k <= hi]
        ax.yaxis.set_major_locator(matplotlib.ticker.FixedLocator(ticks))
        ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.grid(True, which="minor", alpha=0.2)
    else:
        ax.set_ylim(bottom=0.0)
    if len(ax.lines) > 1:
        ax.legend(loc="best", fontsize=9)
    title = f"{meta['crane_name']}: tipping-load chart" if meta.get("crane_name") else "Tipping-load chart"
    note = meta.get("rating_note")
    fig.suptitle(f"{title}\nrated load = {note}" if note else title, fontsize=12)
    return fig
