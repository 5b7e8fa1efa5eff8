"""The files of one crane's chart (docs/reading_charts.md): their names, the load-chart figure,
and the rated chart as CSV text (with its '#' header: basis, step rule, configurations, flags)
and as a printed table. Pure functions of the assembled chart: nothing is written here."""
from __future__ import annotations

import numpy as np
import pandas as pd

#: Wall times of a sweep: written next to the manifest, ignored by git (.gitignore).
RUN_LOG_NAME = "run_log.json"


def crane_description_sha256(cfg) -> str:
    """SHA-256 of the crane description as parsed (every value, canonical JSON): the
    manifest's ``crane_sha256``. It ties a family member's chart to the member itself (base
    file included), which the family file's bytes alone do not."""
    import hashlib

    from .atomic import to_json_text

    return hashlib.sha256(to_json_text(cfg.model_dump(mode="json")).encode()).hexdigest()


def chart_file_name(motion: str, ext: str, stem: str = "load_chart") -> str:
    """load_chart.csv for the paper's motion, load_chart_<motion>.csv for the others."""
    return f"{stem}.{ext}" if motion == "full" else f"{stem}_{motion}.{ext}"


def flag_notes(cfg) -> dict[str, str]:
    """What each model-validity flag of the chart means, with the config's limits."""
    v = cfg.validity
    return {"large_deflection": f"tip deflection > {v.max_tip_deflection_fraction:.0%} of the boom",
            "large_swing": f"load swing > {v.max_swing_deg:g}°",
            "slack_rope": "rope tension ≤ 0",
            "buckling": f"axial force > {v.max_buckling_ratio:g} of the boom's buckling load",
            "rear_tipping": "front jack reaction F_B ≤ 0 (tips backwards)"}


def _provenance(chart: pd.DataFrame, provenance: dict | None) -> dict:
    """The figures' stamp: ``provenance``, with ``rigid`` from the chart's ``boom`` column when
    it is not given (a chart made through the Python API)."""
    prov = dict(provenance or {})
    if "rigid" not in prov and "boom" in chart and len(chart):
        prov["rigid"] = bool((chart["boom"] == "rigid").any())
    return prov


def _crane_title(cfg, motion: str) -> str:
    return cfg.name if motion == "full" else f"{cfg.name} (motion: {motion})"


def load_chart_plot(cfg, chart: pd.DataFrame, motion: str = "full", scale: str = "auto",
                    provenance: dict | None = None):
    """``load_chart.png``: capacity over the radius, every curve, flagged points marked;
    ``provenance``: the stamp's (:func:`~flexcrane_cli.io.layout.provenance`)."""
    from ..charts.chart import rating_basis
    from ..charts.load_case_basis import short_words
    from .figures import load_chart_figure

    basis = rating_basis(cfg.chart)
    plotted = chart.replace([np.inf, -np.inf], np.nan)
    note = basis["text"] + (f"\n{short_words(cfg)}" if short_words(cfg) else "")
    return load_chart_figure(plotted, dict(_provenance(chart, provenance), crane_name=_crane_title(cfg, motion),
                                           rating_note=note,
                                           rated_label=basis["envelope_label"],
                                           gravity_m_s2=cfg.gravity_m_s2,
                                           flag_notes=flag_notes(cfg)), scale=scale)


def rated_chart_files(cfg, chart: pd.DataFrame, motion: str = "full",
                      provenance: dict | None = None) -> tuple[str, object]:
    """``rated_chart.csv`` (text: '#' header lines, then the table) and ``rated_chart.png``;
    ``provenance``: the stamp's (boom, config and its hash)."""
    from ..charts.chart import (STEP_RULE, boom_text, rated_chart, rated_configurations,
                                rating_basis)
    from .figures import rated_chart_figure

    basis = rating_basis(cfg.chart, load_cases=cfg)
    notes = flag_notes(cfg)
    plotted = chart.replace([np.inf, -np.inf], np.nan)
    table = rated_chart(plotted, cfg.gravity_m_s2, cfg.chart.structural_limit_kN)
    heads = {stem: text for stem, text, _ in rated_configurations(plotted)}
    prov = _provenance(chart, provenance)
    fig = rated_chart_figure(table, dict(prov, crane_name=_crane_title(cfg, motion),
                                         rating_note=basis["text"], step_rule=STEP_RULE,
                                         configurations=heads, flag_notes=notes))
    header = [f"{cfg.name}: rated loads per radius (m) and configuration, in t (the mass whose "
              f"weight is the rated load, g = {cfg.gravity_m_s2:g} m/s^2) and kN",
              f"boom: {boom_text(cfg, prov.get('rigid', False))}",
              f"rating basis: {basis['text']}", STEP_RULE,
              "configurations: " + "; ".join(f"{k} = {v}" for k, v in heads.items()),
              "flags: model-validity flags of the chart points behind the values: "
              + "; ".join(f"{k} = {v}" for k, v in notes.items())]
    text = "".join(f"# {line}\n" for line in header)
    text += table.to_csv(index=False, float_format="%.6g", lineterminator="\n")
    return text, fig
