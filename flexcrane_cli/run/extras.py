"""Orchestration of the chart extras: safe luffing time, LMI table, report (docs/safe_luffing.md, lmi.md, report.md).

Thin glue: the physics is in :mod:`~flexcrane_cli.charts.safe_luffing` and :mod:`~flexcrane_cli.charts.lmi`, the figures in
:mod:`operator_figures`, the HTML in :mod:`report`. Files are written all together
(:class:`~flexcrane_cli.io.commit.StagedOutput`).
"""
from __future__ import annotations

import pandas as pd

from ..dynamics.motion import MOTION_DIRECTION
from ..dynamics.simulate import SimulationError

RATED_CASE = "rated load (rated chart)"


class ExtrasError(RuntimeError):
    """A numerical failure in an extra output, with what to try."""


def published_rated_kN(cfg, chart: pd.DataFrame) -> tuple[list[float], list[float]]:
    """Radii and the rated load of the published rated chart at each (``rated_chart.csv``,
    column envelope_kN: stepped and rounded down): the one rated load every output quotes."""
    from ..charts.chart import rated_chart
    from ..charts.coverage import definition_labels

    table = rated_chart(chart.replace([float("inf"), -float("inf")], float("nan")),
                        cfg.gravity_m_s2, cfg.chart.structural_limit_kN, definition_labels(cfg))
    return ([float(r) for r in table.radius_m], [float(w) for w in table.envelope_kN])


def rated_case(chart: pd.DataFrame) -> str:
    """The load case name of the rated load: of the rated chart, or of a static-only chart
    (``crane-chart luffing-time`` computes no dynamic curve)."""
    return RATED_CASE if (chart.curve == "dynamic").any() else "rated load (static chart)"


def safe_luffing_loads(cfg, chart: pd.DataFrame, loads_kN=None) -> tuple[list[float], list[list[float]],
                                                                          list[list[str]]]:
    """Radii, the loads per radius (the published rated load, then ``loads_kN``) and their
    case names."""
    radii, rated = published_rated_kN(cfg, chart)
    case = rated_case(chart)
    loads, cases = [], []
    for w in rated:
        loads.append([w] + [float(x) for x in (loads_kN or [])])
        cases.append([case] + [f"{float(x):g} kN" for x in (loads_kN or [])])
    return radii, loads, cases


def _safe_luffing_task(task) -> list[dict]:
    from ..charts.safe_luffing import safe_luffing_times, to_rows

    crane, radii, loads, cases, direction, motion = task
    cfg, model = crane.cfg, crane.run_model
    pts = safe_luffing_times(model, cfg, radii, loads, direction=direction, motion=motion)
    rows = to_rows(model, cfg, pts)
    flat_cases = [c for cs in cases for c in cs]
    for row, case in zip(rows, flat_cases):
        row["load_case"] = case
    return rows


def safe_luffing_table(crane, chart, motion=None, loads_kN=None, jobs=None) -> pd.DataFrame:
    """``safe_luffing_time.csv``: one row per motion direction, radius and load (``crane``: a
    :class:`~charts.plan.BuiltCrane`, sent to the workers as it is)."""
    from .executor import make_executor, run_all

    from ..charts.coverage import chart_definitions

    cfg = crane.cfg
    radii, loads, cases = safe_luffing_loads(cfg, chart, loads_kN)
    tasks = [(crane, radii, loads, cases, d, kind) for kind in chart_definitions(cfg, motion)
             for d in (cfg.motion.directions if kind == "full" else [MOTION_DIRECTION[kind]])]
    try:
        parts = run_all(make_executor(jobs), _safe_luffing_task, tasks)
    except SimulationError as exc:
        raise ExtrasError(f"safe luffing time: {exc}") from None
    return pd.DataFrame([row for p in parts for row in p])


def lmi_outputs(crane, chart, motion=None) -> pd.DataFrame:
    """``lmi_table.csv`` for the chart's radii: the published rated load, the static tipping
    load; the dynamic rows for every motion definition of the chart."""
    from ..charts.lmi import lmi_table

    cfg, model = crane.cfg, crane.run_model
    radii, rated = published_rated_kN(cfg, chart)
    static = chart[chart.curve == "static"].assign(_r=lambda d: d.radius_m.astype(float).round(9))
    tipping = static.set_index("_r").tipping_load_kN.astype(float).reindex(
        [round(r, 9) for r in radii]).to_numpy()
    try:
        return lmi_table(model, cfg, radii, rated, tipping, motion)
    except SimulationError as exc:
        raise ExtrasError(f"LMI table: {exc}") from None


def outrigger_outputs(crane, chart, slew=None) -> tuple[pd.DataFrame, dict]:
    """``outrigger_loads.csv`` and its figure's data at the published rated loads
    (docs/lift_planning.md)."""
    from ..charts.outrigger_table import figure_meta, outrigger_table

    radii, rated = published_rated_kN(crane.cfg, chart)
    try:
        df = outrigger_table(crane, chart, radii, rated, slew)
    except SimulationError as exc:
        raise ExtrasError(f"outrigger loads: {exc}") from None
    return df, figure_meta(crane, df)


def compute_extras(crane, chart, motion=None, lmi=False, safe_luffing=False,
                   loads_kN=None, jobs=None, outriggers=False, slew=None) -> dict:
    """The extra tables with their figure functions and figure metadata, by file stem.
    Everything that can fail numerically happens here, before anything is written."""
    cfg = crane.cfg
    tables = {}
    if outriggers:
        df, meta = outrigger_outputs(crane, chart, slew)
        tables["outrigger_loads"] = (df, "outriggers", meta)
    if lmi:
        tables["lmi_table"] = (lmi_outputs(crane, chart, motion), "lmi",
                               dict(crane_name=cfg.name, bore_mm=1e3 * cfg.cylinder.inner_diameter_m))
    if safe_luffing:
        sl = cfg.safe_luffing
        tables["safe_luffing_time"] = (
            safe_luffing_table(crane, chart, motion, loads_kN, jobs), "safe_luffing",
            dict(crane_name=cfg.name, margin_kN=sl.margin_kN, ramp_s=sl.ramp_s,
                 shortest_time_s=sl.shortest_time_s, longest_time_s=sl.longest_time_s))
    return tables


def stage_extras(stage, tables: dict, stamp: dict | None = None) -> list[str]:
    """Stage the computed extras (CSV + figure each) in an open output stage; ``stamp``: the
    figures' provenance (:func:`~flexcrane_cli.io.layout.provenance`)."""
    from ..io.operator_figures import lmi_figure, safe_luffing_figure
    from ..io.outrigger_figures import outrigger_figure

    figure = {"lmi": lmi_figure, "safe_luffing": safe_luffing_figure,
              "outriggers": outrigger_figure}
    written = []
    for stem, (df, kind, meta) in tables.items():
        stage.write_csv(f"{stem}.csv", df, float_format="%.6g")
        stage.save_figure(f"{stem}.png", figure[kind](df, dict(stamp or {}, **meta)))
        written += [f"{stem}.csv", f"{stem}.png"]
    return written
