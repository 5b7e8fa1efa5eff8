"""The three figures of every chart folder, by file stem: ``load_chart.png``,
``rated_chart.png`` and ``range_diagram.png`` (io/chart_files.py, io/range_diagram.py), as one
pure function of the chart, so that a sweep can render them in its worker processes
(docs/speed.md, issue 22)."""
from __future__ import annotations

import pandas as pd

from .atomic import figure_png
from .chart_files import load_chart_plot, rated_chart_plot
from .range_diagram import range_diagram_figure

#: The figures of every chart folder, by file stem (:func:`chart_figure`).
CHART_FIGURES = ("load_chart", "rated_chart", "range_diagram")


def chart_figure(stem: str, cfg, chart: pd.DataFrame, motion: str | None = None,
                 scale: str = "auto", provenance: dict | None = None):
    """One of :data:`CHART_FIGURES` of a chart (a matplotlib Figure)."""
    if stem == "load_chart":
        return load_chart_plot(cfg, chart, motion, scale, provenance)
    if stem == "rated_chart":
        return rated_chart_plot(cfg, chart, motion, provenance)
    if stem == "range_diagram":
        return range_diagram_figure(cfg, chart, motion, provenance)
    raise ValueError(f"no chart figure {stem!r}; one of {', '.join(CHART_FIGURES)}")


def chart_figure_png(job: tuple) -> bytes:
    """``job`` = (stem, cfg, chart, motion, scale, provenance): the figure's PNG bytes, as
    ``StagedOutput.save_figure`` writes them (a pure function: the sweep renders the figures of
    all its charts in its worker processes, docs/speed.md)."""
    return figure_png(chart_figure(*job))
