"""Matplotlib figures of one simulation history and of the load chart.

Uses the object API (``Figure`` + ``FigureCanvasAgg``), never pyplot, so no
global figure state is kept; every function returns a new ``Figure``.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import re

import matplotlib
import matplotlib.ticker

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .layout import fit_suptitle, stamp, stamp_height_in, text_height_in, wrap_to_width  # noqa: E402

__all__ = [
    "amplitude_spectrum",
    "deflection_columns",
    "spectrogram_over_angle",
    "first_tipping_angle_deg",
    "piston_force_figure",
    "deflection_figure",
    "tip_response_figure",
    "tipping_figure",
    "load_chart_figure",
    "rated_chart_figure",
    "flagged_points",
    "history_figures",
    "HISTORY_FIGURE_NAMES",
]

from .figure_names import HISTORY_FIGURE_NAMES  # noqa: E402

_N_PER_KN = 1e3
_MM_PER_M = 1e3
_FFT_MAX_HZ = 10.0
_CURVES = ("static", "dynamic", "envelope", "manufacturer", "slewing", "slewing_static")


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

    from scipy import signal as sp_signal  # here: its import alone is ~1 s (docs/speed.md)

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
    """Boom angle where the rear-jack reaction F_A first reaches zero, else None.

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


_DEFL_COLUMN_RE = re.compile(r"^defl_node(\d+)_s(-?[\d.]+)m_m$")
_QUASI_STATIC_PREFIX = "quasi_static_"


def deflection_columns(history: pd.DataFrame) -> dict[int, tuple[str, float]]:
    """Node number -> (history column, station s in m) of every deflection column
    (named ``defl_node<j>_s<s>m_m``, see :func:`~flexcrane_cli.geometry.stations.deflection_column`)."""
    out = {}
    for c in history.columns:
        m = _DEFL_COLUMN_RE.match(str(c))
        if m:
            out[int(m.group(1))] = (str(c), float(m.group(2)))
    return out


def _deflection_column(history: pd.DataFrame, node: int) -> str:
    """History column holding the transverse deflection of ``node`` [m]; ValueError if absent."""
    cols = deflection_columns(history)
    if node not in cols:
        have = ", ".join(str(n) for n in sorted(cols)) or "none"
        raise ValueError(f"history lacks the deflection column of node {node} "
                         f"(defl_node{node}_s<station>m_m); nodes present: {have}")
    return cols[node][0]


def plain_text(text) -> str:
    """User text (a crane or station name) as literal figure text: a '$' is escaped, so that
    matplotlib never parses '$...$' as mathtext (an unknown command would fail the figure)."""
    return str(text).replace("$", r"\$")


def _node_label(history: pd.DataFrame, node: int, meta: Mapping[str, Any]) -> str:
    """Legend text of a node, e.g. 'node 13, s = 19.50 m (tip)'."""
    s_m = deflection_columns(history)[node][1]
    name = (meta.get("node_stations") or {}).get(node)
    if name is None:
        named = ""
    else:
        try:
            named = f" (nearest to {float(name):g} m)"
        except ValueError:
            named = f" ({plain_text(name)})"
    return f"node {node}, s = {s_m:.2f} m{named}"


def _run_label(meta: Mapping[str, Any]) -> str:
    """One-line description of a run, e.g. 'Crane X, 100 kN, luffing up in 10 s, flexible boom'."""
    parts = []
    if meta.get("crane_name"):
        parts.append(plain_text(meta["crane_name"]))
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
    """Figure title: what is shown, plus the run description on a second line (wrapped to
    the figure's width); the provenance stamp at the bottom (:func:`layout.stamp`)."""
    label = _run_label(meta)
    fit_suptitle(fig, f"{what}\n{label}" if label else what)
    stamp(fig, meta)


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
    peak_m = {n: float(np.nanmax(np.abs(history[_deflection_column(history, n)]), initial=0.0)) for n in nodes}
    largest_m = max(peak_m.values(), default=0.0)
    if largest_m <= 0.0:
        return list(nodes), []
    small = [n for n in nodes if peak_m[n] < small_ratio * largest_m]
    large = [n for n in nodes if n not in small]
    return large, small


def deflection_figure(
    history: pd.DataFrame,
    meta: Mapping[str, Any],
    nodes: Sequence[int],
    small_ratio: float = 0.05,
) -> Figure:
    """Transverse node deflections [mm] vs boom angle θ [deg] at the plotted ``nodes``
    (chosen by boom station, :mod:`~flexcrane_cli.geometry.stations`; legend: node, station, name).

    Nodes whose peak deflection is below ``small_ratio`` of the largest one
    (e.g. a node in the foot span near A0) get their own lower subplot with its own
    scale, so they stay visible.
    """
    if not nodes:
        raise ValueError("nodes must not be empty")
    _require_columns(history, ["theta_deg"], "history")
    for n in nodes:
        _deflection_column(history, n)
    large, small = _split_small_nodes(history, nodes, small_ratio)
    groups = [g for g in (large, small) if g]
    fig, axes = _new_figure(len(groups), (8.0, 5.0 if len(groups) == 1 else 7.0), sharex=True)

    theta_deg = history["theta_deg"]
    for ax, group in zip(axes, groups):
        for node in group:
            color = f"C{list(nodes).index(node) % 10}"  # same colour per node everywhere
            ax.plot(theta_deg, history[_deflection_column(history, node)] * _MM_PER_M, color=color,
                    lw=1.3, label=_node_label(history, node, meta))
        ax.set_ylabel("deflection [mm]")
        if len(nodes) > 1:
            ax.legend(loc="best", fontsize=9)
    if len(groups) == 2:
        axes[1].set_title("small deflections (own scale)", fontsize=10)
    axes[-1].set_xlabel("boom angle θ [deg]")
    _set_titles(fig, "Transverse boom deflections", meta)
    return fig


def _frequency_columns(modes: pd.DataFrame | None) -> list[str]:
    """The ``f<k>_Hz`` columns of a loaded-frequency table, in mode order."""
    if modes is None:
        return []
    cols = [c for c in modes.columns if re.fullmatch(r"f\d+_Hz", str(c))]
    return sorted(cols, key=lambda c: int(c[1:-3]))


def spectrogram_window_s(record_s: float) -> float:
    """STFT window length: a fifth of the record, within 1–4 s (≥ 0.25–1 Hz resolution with a
    blur of a fifth of the motion in boom angle); never longer than half the record."""
    return float(min(max(record_s / 5.0, 1.0), 4.0, record_s / 2.0))


def spectrogram_over_angle(t_s, theta_deg, signal, window_s: float):
    """Short-time amplitude spectrum of a uniformly sampled signal, segments placed at the boom
    angle of their centre time. Returns (theta_deg (n_seg,), freq_Hz (n_f,), amplitude
    (n_f, n_seg)), amplitude scaled like :func:`amplitude_spectrum` (Hann window, 90 % overlap,
    zero-padded 4x)."""
    t = np.asarray(t_s, float)
    x = np.asarray(signal, float)
    dt_s = (t[-1] - t[0]) / (len(t) - 1)
    nper = max(8, min(len(t), int(round(window_s / dt_s))))
    from scipy import signal as sp_signal

    win = sp_signal.get_window("hann", nper)
    freq_Hz, t_seg, Z = sp_signal.stft(x, fs=1.0 / dt_s, window=win, nperseg=nper,
                                       noverlap=int(0.9 * nper), nfft=4 * nper, boundary=None,
                                       padded=False, detrend="linear", scaling="spectrum")
    amp = 2.0 * np.abs(Z)  # 'spectrum' scaling: |Z| = half the amplitude of a sinusoid
    th = np.interp(t[0] + t_seg, t, np.asarray(theta_deg, float))
    order = np.argsort(th)
    return th[order], freq_Hz, amp[:, order]


def tip_response_figure(history: pd.DataFrame, meta: Mapping[str, Any], node: int | None = None,
                        modes: pd.DataFrame | None = None) -> Figure:
    """Response of a boom node (default: the tip, the last node), docs/simulate.md.

    (a) deflection [mm] vs time and its quasi-static part (the boom at rest at the same θ,
    column ``quasi_static_defl_…``); (b) amplitude spectrum of the dynamic part (deflection
    minus quasi-static; a linear trend is removed when the quasi-static column is absent) with
    the loaded-crane frequencies of ``modes`` (``modal.loaded_frequency_table`` over the run's
    angles) marked as bands; (c) spectrogram of the dynamic part over the boom angle with those
    frequencies overlaid (the paper's chirp, Fig. 9).
    """
    cols = deflection_columns(history)
    if node is None:
        if not cols:
            raise ValueError("history lacks deflection columns (defl_node<j>_s<station>m_m)")
        node = max(cols)
    column = _deflection_column(history, node)
    _require_columns(history, ("t_s", "theta_deg"), "history")
    t_s = history["t_s"].to_numpy(dtype=float)
    theta_deg = history["theta_deg"].to_numpy(dtype=float)
    defl_mm = history[column].to_numpy(dtype=float) * _MM_PER_M
    qs_column = _QUASI_STATIC_PREFIX + column
    has_qs = qs_column in history.columns
    if has_qs:
        qs_mm = history[qs_column].to_numpy(dtype=float) * _MM_PER_M
        dynamic_mm = defl_mm - qs_mm
        what = "deflection − quasi-static"
    else:
        qs_mm = None
        dynamic_mm = defl_mm
        what = "deflection, linear trend removed"
    freq_Hz, amp_mm = amplitude_spectrum(t_s, dynamic_mm)
    record_s = float(t_s[-1] - t_s[0])
    f_cols = _frequency_columns(modes)
    if f_cols:
        in_run = modes[(modes["theta_deg"] >= theta_deg.min() - 1e-9)
                       & (modes["theta_deg"] <= theta_deg.max() + 1e-9)]
        modes = in_run if len(in_run) else modes
    f_max = _FFT_MAX_HZ

    fig, (ax_t, ax_f, ax_s) = _new_figure(3, (8.0, 10.5))
    ax_t.plot(t_s, defl_mm, color="C0", lw=1.2, label="deflection", gid="deflection")
    if qs_mm is not None:
        ax_t.plot(t_s, qs_mm, color="0.3", lw=1.0, ls="--", label="quasi-static (boom at rest at θ)",
                  gid="quasi_static")
        ax_t.legend(loc="best", fontsize=9)
    ax_t.set_xlabel("time t [s]")
    ax_t.set_ylabel("deflection [mm]")
    ax_t.set_title(f"(a) {_node_label(history, node, meta)}", fontsize=10)

    ax_f.plot(freq_Hz, amp_mm, color="C1", lw=1.2, gid="spectrum", label=f"spectrum of {what}")
    for k, c in enumerate(f_cols):
        lo, hi = float(modes[c].min()), float(modes[c].max())
        if lo > f_max:
            continue
        name = "load swing" if k == 0 else f"boom mode {k}"
        ax_f.axvspan(lo, max(hi, lo + 0.02), color=f"C{k + 2}", alpha=0.25, gid=f"modes_{c}",
                     label=f"modes {c[:-3]} ({name}): {lo:.2f}–{hi:.2f} Hz")
    ax_f.set_xlim(0.0, min(f_max, float(freq_Hz[-1])))
    ax_f.set_xlabel("frequency [Hz]")
    ax_f.set_ylabel("amplitude [mm]")
    ax_f.set_title(f"(b) amplitude spectrum of the dynamic part ({what})", fontsize=10)
    ax_f.legend(loc="upper right", fontsize=8)
    _mark_spectrum_peak(ax_f, freq_Hz, amp_mm, 2.0 / record_s if record_s > 0 else 0.0)

    window_s = spectrogram_window_s(record_s)
    th_seg, f_seg, amp_seg = spectrogram_over_angle(t_s, theta_deg, dynamic_mm, window_s)
    shown = f_seg <= f_max
    peak = float(amp_seg[shown].max()) if amp_seg[shown].size else 0.0
    if peak > 0.0:
        level_dB = 20 * np.log10(np.maximum(amp_seg[shown], 1e-300) / peak)
        mesh = ax_s.pcolormesh(th_seg, f_seg[shown], level_dB, shading="nearest", cmap="magma",
                               vmin=-40.0, vmax=0.0, gid="spectrogram")
        fig.colorbar(mesh, ax=ax_s, label="amplitude [dB re max]")
    else:  # a rigid boom: nothing vibrates
        ax_s.text(0.5, 0.5, "no dynamic deflection (rigid boom)", transform=ax_s.transAxes,
                  ha="center", va="center", gid="spectrogram")
    for k, c in enumerate(f_cols):
        if float(modes[c].min()) > f_max:
            continue
        name = "load swing" if k == 0 else f"boom mode {k}"
        ax_s.plot(modes["theta_deg"], modes[c], color="white" if k == 0 else ("cyan", "lime", "yellow")[(k - 1) % 3],
                  lw=1.2, ls="--", marker=".", ms=4, gid=f"modes_{c}", label=f"modes {c[:-3]} ({name})")
    ax_s.set_ylim(0.0, f_max)
    ax_s.set_xlim(float(theta_deg.min()), float(theta_deg.max()))
    ax_s.set_xlabel("boom angle θ [deg]")
    ax_s.set_ylabel("frequency [Hz]")
    ax_s.set_title(f"(c) spectrogram of the dynamic part ({window_s:g} s Hann windows) "
                   "and the loaded-crane frequencies (modes)", fontsize=10)
    if f_cols:
        ax_s.legend(loc="upper left", fontsize=8, framealpha=0.6)
    _set_titles(fig, f"Response of node {node}", meta)
    return fig


def _mark_spectrum_peak(ax: Axes, freq_Hz: np.ndarray, amp: np.ndarray, min_Hz: float = 0.0) -> None:
    """Annotate the highest peak inside the plotted range above ``min_Hz`` (below two periods
    per record a 'frequency' is the record length, not the signal)."""
    in_range = (freq_Hz > max(min_Hz, 0.0)) & (freq_Hz <= _FFT_MAX_HZ)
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
    """Rear-jack reaction F_A [kN] (paper eq. 21) vs boom angle θ, the tipping region F_A ≤ 0
    shaded: the crane tips about the front jacks when the rear jacks lift off."""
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
    ax.set_ylabel("rear-jack reaction F_A [kN]")
    ax.legend(loc="best")
    _set_titles(fig, "Rear-jack reaction F_A (the crane tips when it reaches 0)", meta)
    return fig


def history_figures(history: pd.DataFrame, meta: Mapping[str, Any], nodes: Sequence[int] | None = None,
                    modes: pd.DataFrame | None = None) -> dict[str, Figure]:
    """All figures of one simulation, keyed by PNG file name: deflections at the plotted
    ``nodes`` (default: every node in the history), the tip response with the loaded-crane
    frequencies ``modes``."""
    nodes = list(nodes) if nodes is not None else sorted(deflection_columns(history))
    return {
        "piston_force.png": piston_force_figure(history, meta),
        "deflections.png": deflection_figure(history, meta, nodes),
        "tip_response.png": tip_response_figure(history, meta, modes=modes),
        "tipping.png": tipping_figure(history, meta),
    }


# ---------------------------------------------------------------------------
# load chart
# ---------------------------------------------------------------------------


#: Line style, marker and legend name of each motion definition on the load chart (the full
#: range: solid up, dash-dot down).
_DEFINITION_STYLE = {"full": ("-", "o", "full range"), "from_radius": (":", "^", "start at R"),
                     "to_radius": ((0, (4, 2)), "v", "stop at R"),
                     "lmi_stop": ((0, (1, 1)), "x", "LMI stop")}


def _dynamic_label(direction: str, motion_time_s: float) -> str:
    """Legend label of a dynamic curve, e.g. 'dynamic 10 s up'."""
    return f"dynamic {motion_time_s:g} s {direction}".rstrip()


#: Marker style of each model-validity flag on the load chart (docs/reading_charts.md).
_FLAG_STYLE = {
    "large_deflection": dict(marker="^", color="red", ms=10),
    "large_swing": dict(marker="o", color="magenta", ms=12),
    "slack_rope": dict(marker="v", color="darkorange", ms=10),
}
_OTHER_FLAG_STYLE = dict(marker="P", color="gray", ms=10)
CHART_SCALES = ("auto", "linear", "log")


def flagged_points(chart: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Flag name -> the chart rows (dynamic and envelope curves) whose run at the tipping load
    had that model-validity flag over the deciding part of the motion."""
    rows = chart[chart["curve"].isin(["dynamic", "envelope"])]
    if "validity" not in rows:
        return {}
    out: dict[str, list] = {}
    for idx, v in rows["validity"].items():
        v = str(v)
        if v in ("ok", "", "nan", "no tipping found"):
            continue
        for flag in v.split("+"):
            out.setdefault(flag, []).append(idx)
    return {flag: rows.loc[idx] for flag, idx in sorted(out.items())}


def _curve_style(chart: pd.DataFrame):
    """(rows, plot kwargs) of every curve of a load chart, in legend order."""
    out = []
    static = chart[chart["curve"] == "static"]
    if not static.empty:
        out.append((static, dict(color="black", lw=3.0, marker="s", ms=4, label="static", zorder=2)))
    dynamic = chart[chart["curve"] == "dynamic"]
    times_s = sorted(dynamic["motion_time_s"].dropna().unique())
    cmap = matplotlib.colormaps["viridis"]
    motion = (dynamic["motion"].fillna("").astype(str).replace({"": "full", "nan": "full"})
              if "motion" in dynamic else pd.Series("full", index=dynamic.index))
    order = {m: i for i, m in enumerate(_DEFINITION_STYLE)}
    groups = dynamic.assign(_m=motion.map(order).fillna(0)).groupby(["_m", "direction", "motion_time_s"], sort=True)
    for (m_index, direction, time_s), group in groups:
        kind = list(_DEFINITION_STYLE)[int(m_index)]
        shade = times_s.index(time_s) / max(len(times_s) - 1, 1)
        ls, marker, name = _DEFINITION_STYLE[kind]
        if kind == "full":
            ls = "-" if direction != "down" else "-."
        label = _dynamic_label(str(direction), float(time_s))
        if kind != "full" or motion.nunique() > 1:
            label += f", {name}"
        out.append((group, dict(color=cmap(0.85 * shade), ls=ls, lw=1.5, marker=marker, ms=4,
                                label=label, zorder=3)))
    out += _slewing_styles(chart)
    envelope = chart[chart["curve"] == "envelope"]
    if not envelope.empty:
        out.append((envelope, dict(color="darkred", ls="--", lw=2.0, marker="D", ms=4, label="envelope", zorder=4)))
    return out


def _slewing_styles(chart: pd.DataFrame):
    """The slewing motion's curves (docs/slewing_motion.md): at rest over the slew range, and
    one per slew time."""
    out = []
    rest = chart[chart["curve"] == "slewing_static"]
    if not rest.empty:
        out.append((rest, dict(color="dimgrey", lw=2.0, ls=":", marker="s", ms=3, zorder=2,
                               label=f"at rest slewed over {rest['direction'].iloc[0]}")))
    slewing = chart[chart["curve"] == "slewing"]
    cmap = matplotlib.colormaps["autumn"]
    times = sorted(slewing["motion_time_s"].dropna().unique(), reverse=True)
    for k, time_s in enumerate(times):
        group = slewing[slewing["motion_time_s"] == time_s]
        out.append((group, dict(color=cmap(0.7 * k / max(len(times) - 1, 1)), lw=1.5, ls="--",
                                marker="^", ms=4, zorder=3,
                                label=f"slewing {group['direction'].iloc[0]} in {time_s:g} s")))
    return out


def plain_log_ticks(axis, lo: float, hi: float) -> None:
    """Ticks 1, 2, 3, 5 x 10^k between lo and hi, written as plain numbers."""
    ticks = [v * 10.0**k for k in range(-2, 6) for v in (1, 2, 3, 5) if lo <= v * 10.0**k <= hi]
    axis.set_major_locator(matplotlib.ticker.FixedLocator(ticks))
    axis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def load_chart_figure(chart: pd.DataFrame, meta: Mapping[str, Any], scale: str = "auto") -> Figure:
    """Capacity [kN, and t on the right axis] vs radius [m]: static, dynamic, envelope, rated and
    manufacturer curves, a marker at every computed radius, flagged chart points marked.

    ``meta``: ``crane_name``; ``rating_note`` (the rating basis, in the title);
    ``rated_label`` (legend text of the rated curve); ``gravity_m_s2`` (for the t axis);
    ``flag_notes`` (flag name -> what it means, for the legend). ``scale``: 'linear', 'log' or
    'auto' (log when the capacities span more than a factor 8).
    """
    if scale not in CHART_SCALES:
        raise ValueError(f"scale must be one of {', '.join(CHART_SCALES)}, got {scale!r}")
    _require_columns(
        chart, ("curve", "direction", "motion_time_s", "radius_m", "tipping_load_kN", "rated_load_kN"), "chart"
    )
    unknown = sorted(set(chart["curve"]) - set(_CURVES))
    if unknown:
        raise ValueError(f"chart has unknown curve(s): {', '.join(map(str, unknown))}")

    chart = chart.sort_values("radius_m", kind="stable")
    styles = _curve_style(chart)
    # many curves (the operator motions): the legend goes below the axes, the figure grows
    below = len(styles) > 8
    fig, (ax,) = _new_figure(figsize_in=(9.0, 9.0 if below else 6.5))

    for rows, style in styles:
        ax.plot(rows["radius_m"], rows["tipping_load_kN"], **style)

    envelope = chart[chart["curve"] == "envelope"]
    rated = envelope.dropna(subset=["rated_load_kN"])
    if not rated.empty:
        # the step rule of the rated chart: the value at R_i holds on (R_(i-1), R_i] and values
        # never rise with the radius (chart.rated_chart)
        stepped = np.fmin.accumulate(rated["rated_load_kN"].to_numpy(dtype=float))
        ax.plot(rated["radius_m"], stepped, color="tab:blue", lw=2.0, marker="o", ms=4, drawstyle="steps-pre",
                label=(meta.get("rated_label") or "rated (envelope)") + " (step rule)", zorder=4, gid="rated")

    maker = chart[chart["curve"] == "manufacturer"]
    if not maker.empty:
        column, label = "tipping_load_kN", "manufacturer"
        if maker["tipping_load_kN"].isna().all():
            column, label = "rated_load_kN", "manufacturer (rated)"
        ax.plot(maker["radius_m"], maker[column], "s", color="tab:orange", ms=6, mfc="none", mew=1.5, label=label, zorder=5)

    notes = meta.get("flag_notes") or {}
    for flag, rows in flagged_points(chart).items():
        style = _FLAG_STYLE.get(flag, _OTHER_FLAG_STYLE)
        ax.plot(rows["radius_m"], rows["tipping_load_kN"], ls="none", mfc="none", mew=1.6, zorder=6,
                gid=f"flag_{flag}", label=f"flagged: {flag}" + (f" ({notes[flag]})" if flag in notes else ""),
                **style)

    ax.set_xlabel("radius [m]")
    ax.set_ylabel("capacity [kN]")
    values = pd.concat([chart["tipping_load_kN"], chart["rated_load_kN"]]).astype(float)
    values = values[np.isfinite(values) & (values > 0)]
    use_log = scale == "log" or (scale == "auto" and not values.empty and values.max() / values.min() > 8)
    if use_log and not values.empty:
        # small-radius capacities are an order of magnitude above the long-radius ones:
        # a log axis keeps the working range readable
        ax.set_yscale("log")
        ax.set_ylim(values.min() / 1.3, values.max() * 1.3)
        plain_log_ticks(ax.yaxis, *ax.get_ylim())
        ax.grid(True, which="minor", alpha=0.2)
    elif not values.empty:
        ax.set_ylim(0.0, values.max() * 1.08)
    g = meta.get("gravity_m_s2")
    if g:
        sec = ax.secondary_yaxis("right", functions=(lambda kN: kN / g, lambda t: t * g))
        sec.set_ylabel("capacity [t]")
        if use_log:
            lo, hi = ax.get_ylim()
            plain_log_ticks(sec.yaxis, lo / g, hi / g)
    if below:  # under the axes, inside the constrained layout: the stamp strip stays free
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=2, fontsize=8)
    elif len(ax.lines) > 1:
        ax.legend(loc="upper right", fontsize=8)
    title = f"{plain_text(meta['crane_name'])}: tipping-load chart" if meta.get("crane_name") else "Tipping-load chart"
    title += _boom_note(meta)
    note = meta.get("rating_note")
    fit_suptitle(fig, f"{title}\n{note}" if note else title)
    stamp(fig, meta)
    return fig


def _boom_note(meta: Mapping[str, Any]) -> str:
    """' (rigid boom)' for a chart of the rigid boom, '' otherwise (flexible: the stamp says)."""
    return " (rigid boom)" if meta.get("rigid") else ""


_TITLE_PT, _TABLE_PT, _NOTE_PT = 11, 8, 7.5


def _heading(description: str) -> str:
    """Column heading of a rated-chart configuration: "luffing up" / "in 30 s" on two lines; a
    short parenthesis stays ("static" / "(crane at rest)"), a long one is in the notes."""
    head, _, rest = description.partition(" (")
    head = head.replace(" in ", "\nin ")
    return f"{head}\n({rest}" if rest and len(rest) <= 20 else head


def rated_chart_figure(table: pd.DataFrame, meta: Mapping[str, Any]) -> Figure:
    """The rated chart as a table: radius rows x configuration columns, t with kN below, the
    rating basis and the step rule printed under it; cells whose chart point is flagged are
    shaded and marked '*' (explained in the note).

    ``table``: :func:`~flexcrane_cli.charts.chart.rated_chart`; ``meta``: ``crane_name``, ``rating_note``,
    ``step_rule``, ``configurations`` (column stem -> description), ``flag_notes``; optional
    ``coverage`` (lines: what the envelope covers), ``column_note``, ``capped_note`` (cells
    capped at the static value are marked '†' and shaded grey).
    """
    _require_columns(table, ("radius_m", "validity_flags"), "rated chart")
    stems = [c[:-2] for c in table.columns if c.endswith("_t")]
    heads = meta.get("configurations") or {}
    cells, colours = [], []
    for _, row in table.iterrows():
        flagged = {f.split(":")[0] for f in str(row["validity_flags"]).split("; ") if f and f != "nan"}
        capped = set(str(row.get("capped_at_static", "")).split("; "))
        line, shade = [], []
        for stem in stems:
            t, kN = row[f"{stem}_t"], row[f"{stem}_kN"]
            mark = " *" if stem in flagged else (" †" if stem in capped else "")
            line.append("–" if not np.isfinite(t) else f"{t:.2f} t{mark}\n{kN:.1f} kN")
            shade.append({" *": "#f6d3d3", " †": "#e4e4e4"}.get(mark, "white"))
        cells.append(line)
        colours.append(shade)
    n_rows = len(cells)
    notes = meta.get("flag_notes") or {}
    # what the columns hold, the envelope's coverage first (README, "Rated chart")
    lines = [*(meta.get("coverage") or []), meta.get("column_note") or "",
             meta.get("rating_note") or "", meta.get("step_rule") or "", meta.get("capped_note") or ""]
    boom = "boom_angle_deg" in table and "hook_height_m" in table  # docs/lift_planning.md §5
    if boom:
        lines.append("rows: radius; boom angle, hook height (boom head above the ground, "
                     "undeformed boom)")
    lines = [re.sub(r"(\d) s\b", "\\1\u00a0s", x) for x in lines]  # never wrap "0.3 s"
    if any(str(f) not in ("", "nan") for f in table["validity_flags"]):
        lines.append("* shaded: the chart point behind the value is outside the model's validity: "
                     + "; ".join(f"{k} = {v}" for k, v in notes.items()))
    label_in = 1.15 if boom else 0.8  # the row labels' column
    width_in = 1.5 + (label_in - 0.8) + 1.55 * len(stems)
    col_in = (width_in - label_in - 0.1) / max(len(stems), 1)
    text = "\n".join(wrap_to_width(x, width_in - 0.25, _NOTE_PT) for x in lines if x)
    heads_text = [wrap_to_width(heads.get(s, s).replace(" (", "\n(").replace(" in ", "\nin "),
                                col_in - 0.12, _TABLE_PT, "bold") for s in stems]
    head_lines = max((h.count("\n") + 1 for h in heads_text), default=1)
    title = (f"{plain_text(meta['crane_name'])}: rated loads" if meta.get("crane_name") else "Rated loads")
    title = wrap_to_width(f"{title}{_boom_note(meta)} (radius from the slewing axis; 1 t = weight "
                          f"of 1000 kg)", width_in - 0.3, _TITLE_PT)
    stamp_in = stamp_height_in(meta, width_in)
    note_in = text_height_in(text, _NOTE_PT) + 0.1
    title_in = text_height_in(title, _TITLE_PT) + 0.2
    row_in, head_in = 0.45, max(0.45, text_height_in("\n".join(["x"] * head_lines), _TABLE_PT) + 0.1)
    table_in = row_in * n_rows + head_in
    height_in = title_in + table_in + note_in + stamp_in
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    ax = fig.add_axes((label_in / width_in, (note_in + stamp_in) / height_in,
                       1 - (label_in + 0.1) / width_in, table_in / height_in))
    ax.set_axis_off()
    tab = ax.table(cellText=cells, cellColours=colours,
                   rowLabels=[f"{r:g} m\n{a:.1f}°, {h:.1f} m" if boom else f"{r:g} m"
                              for r, a, h in zip(table["radius_m"],
                                                 table.get("boom_angle_deg", table["radius_m"]),
                                                 table.get("hook_height_m", table["radius_m"]))],
                   colLabels=heads_text,
                   bbox=(0.0, 0.0, 1.0, 1.0), cellLoc="center")
    tab.auto_set_font_size(False)
    tab.set_fontsize(_TABLE_PT)
    for (r, c), cell in tab.get_celld().items():
        cell.set_height(head_in if r == 0 else row_in)  # relative: the bbox scales them
        if r == 0:
            cell.set_text_props(weight="bold")
        if c >= 0 and r > 0 and stems[c] == "envelope":
            cell.set_text_props(weight="bold")
    tab.set_gid("rated_table")
    fig.text(0.1 / width_in, (stamp_in + 0.05) / height_in, text, fontsize=_NOTE_PT, va="bottom",
             ha="left", gid="rated_notes")
    fig.suptitle(title, fontsize=_TITLE_PT, y=1 - 0.1 / height_in, va="top")
    stamp(fig, meta)
    return fig
