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
SUMMARY_NAMES = ("family_chart.csv", "family_rated_t.csv", "family_comparison.png",
                 "family_rated_t.png")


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
    boom = varies_boom(members)  # the manufacturer's table (docs/lift_planning.md §5)
    for label, _, chart, cfg in members:
        plotted = chart.replace([np.inf, -np.inf], np.nan)
        table = rated_chart(plotted, cfg.gravity_m_s2, cfg.chart.structural_limit_kN,
                            definition_labels(cfg))
        if boom:
            from .chart_files import with_boom_positions

            table = with_boom_positions(table, cfg).set_index("radius_m")
            rated[f"{label}_t"] = table["envelope_t"]
            rated[f"{label}_boom_angle_deg"] = table["boom_angle_deg"]
            rated[f"{label}_hook_height_m"] = table["hook_height_m"]
        else:
            rated[label] = table.set_index("radius_m")["envelope_t"]
    table = pd.DataFrame(rated).sort_index()
    table.index.name = "radius_m"
    for name, labels in wind_groups(members).items():  # sweep --wind: the envelope over speeds
        cols = rated_columns(table, [(label,) for label in labels])
        table[name] = table[[cols[label] for label in labels]].min(axis=1)
    return long_df, table.reset_index()


def varies_boom(members) -> bool:
    """Whether the members' booms differ (a boom length or another boom dimension): the family
    table is then radius x boom with the boom angle and hook height beside each value."""
    booms = [getattr(cfg, "boom", None) for *_, cfg in members]
    return all(b is not None for b in booms) and len({str(b.model_dump(mode="json")) for b in booms}) > 1


def rated_columns(table: pd.DataFrame, members) -> dict[str, str]:
    """Member label -> the column of its rated load (t) in ``family_rated_t.csv``."""
    return {label: (f"{label}_t" if f"{label}_t" in table else label) for label, *_ in members}


def family_table_figure(family: str, table: pd.DataFrame, members, meta: dict | None = None):
    """``family_rated_t.png``: the family's rated loads (t) as a printed table, radius rows ×
    member columns; a boom family with the boom angle and hook height under each value."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .layout import stamp, stamp_height_in, text_height_in, wrap_to_width

    cols = rated_columns(table, members)
    boom = any(c != label for label, c in cols.items())
    heads, cells = [], []
    for label, _, _, cfg in members:
        heads.append(f"{label}\n(boom {cfg.boom.length_m:g} m)" if boom else label)
    for _, row in table.iterrows():
        line = []
        for label, col in cols.items():
            t = row.get(col, np.nan)
            if not np.isfinite(t):
                line.append("–")
            elif boom:
                line.append(f"{t:.2f} t\n{row[f'{label}_boom_angle_deg']:.1f}°, "
                            f"{row[f'{label}_hook_height_m']:.1f} m")
            else:
                line.append(f"{t:.2f} t")
        cells.append(line)
    col_in = 1.6
    width_in = max(6.0, 0.9 + col_in * len(cols))
    heads = [wrap_to_width(h, col_in - 0.1, 8, "bold") for h in heads]
    note = ("rated load of each member's rated_chart.csv (envelope, step rule, t: the mass whose "
            "weight it is)" + ("; below it the boom angle and the hook height (boom head above "
                               "the ground, undeformed boom); – : outside the member's chart"
                               if boom else ""))
    note = wrap_to_width(note, width_in - 0.3, 7.5)
    base = members[0][3].name.rsplit(" (", 1)[0] if members[0][1] else members[0][3].name  # the crane
    title = wrap_to_width(f"{base}, {family}: rated loads per radius and "
                          f"{'boom length' if boom else 'member'}", width_in - 0.3, 11)
    row_in = 0.45 if boom else 0.28
    head_in = text_height_in("\n".join(["x"] * max(h.count("\n") + 1 for h in heads)), 8) + 0.1
    table_in = row_in * len(cells) + head_in
    stamp_in = stamp_height_in(meta or {}, width_in)
    note_in, title_in = text_height_in(note, 7.5) + 0.1, text_height_in(title, 11) + 0.2
    height_in = title_in + table_in + note_in + stamp_in
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.8 / width_in, (note_in + stamp_in) / height_in, 1 - 0.9 / width_in,
                       table_in / height_in))
    ax.set_axis_off()
    tab = ax.table(cellText=cells, rowLabels=[f"{r:g} m" for r in table.radius_m], colLabels=heads,
                   bbox=(0.0, 0.0, 1.0, 1.0), cellLoc="center")
    tab.auto_set_font_size(False)
    tab.set_fontsize(8)
    for (r, c), cell in tab.get_celld().items():
        cell.set_height(head_in if r == 0 else row_in)
        if r == 0:
            cell.set_text_props(weight="bold")
    tab.set_gid("family_table")
    fig.text(0.1 / width_in, (stamp_in + 0.05) / height_in, note, fontsize=7.5, va="bottom",
             ha="left", gid="family_table_note")
    fig.suptitle(title, fontsize=11, y=1 - 0.1 / height_in, va="top")
    stamp(fig, meta or {})
    return fig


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
        col = rated_columns(table, [(label,)])[label]
        line, = ax1.plot(table.radius_m, table[col], marker="o", ls=ls, ms=3, label=label,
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
        stamp_meta = (stamps or {}).get(inps[0].name)
        fig = family_figure(fam, table, members, stamp_meta)
        table_fig = family_table_figure(fam, table, members, stamp_meta)
        with StagedOutput(Path(out) / fam) as stage:
            stage.write_csv(SUMMARY_NAMES[0], long_df, float_format="%.6g")
            stage.write_csv(SUMMARY_NAMES[1], table, float_format="%.6g")
            stage.save_figure(SUMMARY_NAMES[2], fig)
            stage.save_figure(SUMMARY_NAMES[3], table_fig)
    return ok
