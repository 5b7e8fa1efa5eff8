"""The slewing-sector chart's files (docs/slewing.md): ``sector_chart.csv`` and
``sector_chart.png``, staged with the crane's other chart files. The sector chart itself is
assembled in :mod:`~flexcrane_cli.charts.sectors`; this module only draws and stages it."""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import pandas as pd
from .figures import plain_text


def sector_chart_figure(df: pd.DataFrame, meta: Mapping[str, Any]):
    """Per sector: the envelope tipping load (markers at the computed radii, a thin line to
    guide the eye) and the rated load as the steps of the step rule (the value at R_i holds on
    (R_(i-1), R_i], a running minimum from the smallest radius, charts.chart.STEP_RULE), in kN
    on a log axis with plain numbers and in t on the right. ``meta``: ``crane_name``,
    ``rating_note`` (the rating basis with the structural limit), ``gravity_m_s2`` and the
    provenance stamp's keys."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .figures import plain_log_ticks
    from .layout import fit_suptitle, stamp

    fig = Figure(figsize=(9, 6), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(111)
    env = df[df.curve == "envelope"].replace([np.inf, -np.inf], np.nan)
    for k, (name, d) in enumerate(env.groupby("sector", sort=False)):
        d = d.sort_values("radius_m")
        lo, hi = d.slew_from_deg.iloc[0], d.slew_to_deg.iloc[0]
        span = f"{lo:.0f}°" if lo == hi else f"{lo:.0f}° to {hi:.0f}°"
        lw = max(1.0, 3.5 - 0.7 * k)  # later curves thinner: coinciding sectors stay visible
        line, = ax.plot(d.radius_m, d.tipping_load_kN, marker="o", lw=0.8, ms=2 + lw,
                        label=f"{name} ({span}): tipping", gid=f"tipping_{name}")
        rated = d.rated_load_kN.astype(float).to_numpy()
        stepped = np.fmin.accumulate(np.where(np.isfinite(rated), rated, np.inf))
        ax.plot(d.radius_m, np.where(np.isfinite(stepped), stepped, np.nan), "--", lw=lw,
                marker="s", ms=3, color=line.get_color(), drawstyle="steps-pre",
                label=f"{name}: rated (step rule)", gid=f"rated_{name}")
    values = pd.concat([env.tipping_load_kN, env.rated_load_kN]).astype(float)
    values = values[np.isfinite(values) & (values > 0)]
    ax.set_yscale("log")
    if len(values):
        ax.set_ylim(values.min() / 1.3, values.max() * 1.3)
        plain_log_ticks(ax.yaxis, *ax.get_ylim())
    g = meta.get("gravity_m_s2")
    if g:
        sec = ax.secondary_yaxis("right", functions=(lambda kN: kN / g, lambda t: t * g))
        sec.set_ylabel("hook load [t]")
        lo, hi = ax.get_ylim()
        plain_log_ticks(sec.yaxis, lo / g, hi / g)
    ax.set_xlabel("radius from the slew axis R [m]")
    ax.set_ylabel("hook load [kN]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    title = f"{plain_text(meta.get('crane_name', ''))}: envelope per slewing sector"
    if meta.get("rigid"):
        title += " (rigid boom)"
    fit_suptitle(fig, title + (f"\n{meta['rating_note']}" if meta.get("rating_note") else ""))
    stamp(fig, meta)
    return fig


def writer(crane, stasks: list, results: list, manifest: dict, stamp_meta: dict | None = None):
    """A function staging sector_chart.csv and sector_chart.png with the crane's chart (and
    noting the sectors in the manifest), or None without sector tasks."""
    from ..charts.chart import rating_basis
    from ..charts.sectors import assemble_sector_chart

    if not stasks:
        return None
    cfg = crane.cfg
    df = assemble_sector_chart(crane, stasks, [row for r in results for row in r["rows"]])
    manifest["slewing"] = dict(
        envelope_covers="static; the full-range luffing motions, per sector (the operator "
                        "motions are in the planar chart, load_chart.csv, only)",
        sectors={n: [math.degrees(lo), math.degrees(hi)] for n, lo, hi in stasks[0].sectors},
        n_simulations=sum(r["n_simulations"] for r in results),
        tasks=[{k: r[k] for k in ("label", "n_simulations", "n_batches")} | {"wall_s": round(r["wall_s"], 2)}
               for r in results])
    meta = dict(stamp_meta or {}, crane_name=cfg.name, gravity_m_s2=cfg.gravity_m_s2,
                rating_note=rating_basis(cfg.chart)["text"]
                + "; static and full-range motions only")  # the operator motions are planar

    def write(stage):
        stage.write_csv("sector_chart.csv", df, float_format="%.6g")
        stage.save_figure("sector_chart.png", sector_chart_figure(df, meta))
    return write
