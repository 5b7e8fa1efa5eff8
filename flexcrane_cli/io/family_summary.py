"""The family summary (docs/families.md): every member's chart in one long table, the
rated-load table (radius x member, t) and the comparison figure, written together into
``<out>/<family>/`` only when every member's chart was made."""
from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from .commit import StagedOutput

#: The family summary's files in ``<out>/<family>/``, written (or removed) together.
SUMMARY_NAMES = ("family_chart.csv", "family_rated_t.csv", "family_comparison.png")


def family_summary(members: list[tuple[str, dict, pd.DataFrame, object]]):
    """Long table of every member's chart, and the rated-load table (radius × member, t): each
    member's published rated load, the ``envelope_t`` column of its rated chart (step rule,
    rounded down to 0.01 t: the value its ``rated_chart.csv`` prints). members: (label, values,
    chart, cfg)."""
    from ..charts.chart import rated_chart
    from ..charts.coverage import definition_labels

    long = []
    for label, values, chart, _ in members:
        d = chart.copy()
        for k, v in reversed(list(values.items())):
            d.insert(0, k, v if not isinstance(v, (list, dict)) else str(v))
        d.insert(0, "member", label)
        long.append(d)
    long_df = pd.concat(long, ignore_index=True)
    rated = {}
    for label, _, chart, cfg in members:
        plotted = chart.replace([np.inf, -np.inf], np.nan)
        table = rated_chart(plotted, cfg.gravity_m_s2, cfg.chart.structural_limit_kN,
                            definition_labels(cfg))
        rated[label] = table.set_index("radius_m")["envelope_t"]
    table = pd.DataFrame(rated)
    table.index.name = "radius_m"
    for name, labels in wind_groups(members).items():  # sweep --wind: the envelope over speeds
        table[name] = table[labels].min(axis=1)
    return long_df, table.reset_index()


WIND_KEY = "wind.speed_m_s"


def wind_groups(members) -> dict[str, list[str]]:
    """``sweep --wind``: per crane (the members' other values), the column of the lowest rated
    load over all its wind speeds, ``all_wind_speeds[_<crane>]``, and the members it spans."""
    groups: dict[tuple, list[str]] = {}
    for label, values, _, _ in members:
        if WIND_KEY not in values:
            return {}
        rest = tuple((k, str(v)) for k, v in values.items() if k != WIND_KEY)
        groups.setdefault(rest, []).append(label)
    out = {}
    for rest, labels in groups.items():
        stem = labels[0].rsplit("_wind_speed_m_s-", 1)[0] if len(groups) > 1 else ""
        out["all_wind_speeds" + (f"_{stem}" if stem else "")] = labels
    return out


def family_figure(family: str, table: pd.DataFrame, members, meta: dict | None = None):
    """Left: each member's rated load (t) as the steps of its rated chart (a value holds from
    the next smaller radius up to its own, charts.chart.STEP_RULE); right: the envelope
    tipping loads (t, log axis, plain numbers). ``meta``: the provenance stamp's."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .figures import plain_log_ticks
    from .layout import fit_suptitle, stamp

    ncols = max(1, min(3, len(members)))
    legend_in = 0.2 * math.ceil(len(members) / ncols) + 0.2
    fig = Figure(figsize=(11, 4.8 + legend_in), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplot_mosaic([["rated", "tipping"], ["legend", "legend"]],
                              height_ratios=[4.8, legend_in])
    ax1, ax2 = axes["rated"], axes["tipping"]
    axes["legend"].set_axis_off()
    last = [str(list(v.values())[-1]) for _, v, _, _ in members]  # last varied key: line style
    styles = {v: ("-", "--", ":", "-.")[k % 4] for k, v in enumerate(dict.fromkeys(last))}
    tipping = []
    for (label, _, chart, cfg), ls in zip(members, (styles[v] for v in last)):
        env = chart[chart.curve == "envelope"].replace([np.inf, -np.inf], np.nan).sort_values("radius_m")
        line, = ax1.plot(table.radius_m, table[label], marker="o", ls=ls, ms=3, label=label,
                         drawstyle="steps-pre", gid=f"rated_{label}")
        w_t = env.tipping_load_kN.astype(float) / cfg.gravity_m_s2
        ax2.plot(env.radius_m, w_t, marker="o", ls=ls, lw=1.0, ms=3, color=line.get_color())
        tipping.append(w_t)
    for name in wind_groups(members):
        ax1.plot(table.radius_m, table[name], "k-", lw=2.5, alpha=0.35, drawstyle="steps-pre",
                 label=f"{name} (lowest)")
    ax1.set_title("rated load, envelope (rated_chart.csv; step rule)", fontsize=10)
    ax2.set_title("envelope tipping load (markers: computed radii)", fontsize=10)
    for ax in (ax1, ax2):
        ax.set_xlabel("radius R [m]")
        ax.set_ylabel("load [t]")
        ax.grid(True, which="both", alpha=0.3)
    values = pd.concat(tipping) if tipping else pd.Series(dtype=float)
    values = values[np.isfinite(values) & (values > 0)]
    if len(values):
        ax2.set_yscale("log")
        ax2.set_ylim(values.min() / 1.3, values.max() * 1.3)
        plain_log_ticks(ax2.yaxis, *ax2.get_ylim())
    axes["legend"].legend(*ax1.get_legend_handles_labels(), loc="center", ncols=ncols, fontsize=8,
                          frameon=False)
    fit_suptitle(fig, f"{family}: {len(members)} member(s)" + (" (rigid boom)" if (meta or {}).get("rigid") else ""))
    stamp(fig, meta or {})
    return fig


def write_family_summaries(out: Path, inputs, charts: dict, err, stamps: dict | None = None) -> bool:
    """family_chart.csv, family_rated_t.csv and family_comparison.png in out/<family>/, written
    together, only when every member's chart was made. ``stamps``: member name -> the
    provenance of its figures (:func:`layout.provenance`)."""
    ok = True
    families = {}
    for inp in inputs:
        if inp.family is not None:
            families.setdefault(inp.family, []).append(inp)
    for fam, inps in families.items():
        missing = [i.name for i in inps if i.name not in charts]
        if missing:  # a summary of an earlier run would mix old and new members: it goes
            stale = [n for n in SUMMARY_NAMES if os.path.lexists(Path(out) / fam / n)]
            if stale:
                with StagedOutput(Path(out) / fam) as stage:
                    for n in stale:
                        stage.remove(n)
            err(f"{fam}: no family summary: {len(missing)} member(s) failed ({missing[0]}, ...)"
                + ("; the previous summary was removed" if stale else ""))
            ok = False
            continue
        members = [(i.name.split("/", 1)[1], i.values, *charts[i.name]) for i in inps]
        long_df, table = family_summary(members)
        fig = family_figure(fam, table, members, (stamps or {}).get(inps[0].name))
        with StagedOutput(Path(out) / fam) as stage:
            stage.write_csv(SUMMARY_NAMES[0], long_df, float_format="%.6g")
            stage.write_csv(SUMMARY_NAMES[1], table, float_format="%.6g")
            stage.save_figure(SUMMARY_NAMES[2], fig)
    return ok
