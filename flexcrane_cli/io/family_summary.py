"""The family summary (README "Chart families"): every member's chart in one long table, the
rated-load table (radius x member, t) and the comparison figure, written together into
``<out>/<family>/`` only when every member's chart was made."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .commit import StagedOutput


def family_summary(members: list[tuple[str, dict, pd.DataFrame, object]]):
    """Long table of every member's chart, and the rated-load table (radius × member, t): each
    member's published rated load (its rated_chart.csv, column envelope_t). members: (label,
    values, chart, cfg)."""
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
        table = rated_chart(chart.replace([np.inf, -np.inf], np.nan), cfg.gravity_m_s2,
                            cfg.chart.structural_limit_kN, definition_labels(cfg))
        rated[label] = table.set_index("radius_m").envelope_t
    table = pd.DataFrame(rated)
    table.index.name = "radius_m"
    return long_df, table.reset_index()


def family_figure(family: str, table: pd.DataFrame, members):
    """Rated load (t) over the radius, one line per member, and the envelope tipping loads."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 5))
    ax1, ax2 = fig.add_subplot(121), fig.add_subplot(122)
    last = [str(list(v.values())[-1]) for _, v, _, _ in members]  # last varied key: line style
    styles = {v: ("-", "--", ":", "-.")[k % 4] for k, v in enumerate(dict.fromkeys(last))}
    for (label, _, chart, cfg), ls in zip(members, (styles[v] for v in last)):
        env = chart[chart.curve == "envelope"].replace([np.inf, -np.inf], np.nan)
        line, = ax1.plot(table.radius_m, table[label], "o", ls=ls, ms=3, label=label,
                         drawstyle="steps-pre")
        ax2.plot(env.radius_m, env.tipping_load_kN.astype(float) / cfg.gravity_m_s2, "o", ls=ls,
                 ms=3, color=line.get_color())
    ax1.set_title(f"{family}: rated load (rated_chart.csv, envelope)")
    ax2.set_title("envelope tipping load")
    for ax in (ax1, ax2):
        ax.set_xlabel("radius R (m)")
        ax.set_ylabel("load (t)")
        ax.grid(True, which="both", alpha=0.3)
    ax2.set_yscale("log")
    ax1.legend(fontsize=7)
    fig.tight_layout()
    return fig


def write_family_summaries(out: Path, inputs, charts: dict, err) -> bool:
    """family_chart.csv, family_rated_t.csv and family_comparison.png in out/<family>/, written
    together, only when every member's chart was made."""
    ok = True
    families = {}
    for inp in inputs:
        if inp.family is not None:
            families.setdefault(inp.family, []).append(inp)
    for fam, inps in families.items():
        missing = [i.name for i in inps if i.name not in charts]
        if missing:
            err(f"{fam}: no family summary: {len(missing)} member(s) failed ({missing[0]}, ...)")
            ok = False
            continue
        members = [(i.name.split("/", 1)[1], i.values, *charts[i.name]) for i in inps]
        long_df, table = family_summary(members)
        fig = family_figure(fam, table, members)
        with StagedOutput(Path(out) / fam) as stage:
            stage.write_csv("family_chart.csv", long_df, float_format="%.6g")
            stage.write_csv("family_rated_t.csv", table, float_format="%.4g")
            stage.save_figure("family_comparison.png", fig)
    return ok
