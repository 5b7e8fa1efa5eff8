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


def chart_file_name(motion: str | None, ext: str, stem: str = "load_chart") -> str:
    """load_chart.csv for the default chart (every definition the config covers),
    load_chart_<motion>.csv for one definition alone (``--motion``)."""
    return f"{stem}.{ext}" if motion is None else f"{stem}_{motion}.{ext}"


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


def _crane_title(cfg, motion: str | None) -> str:
    return cfg.name if motion is None else f"{cfg.name} (motion: {motion} only)"


def coverage_lines(cfg, chart: pd.DataFrame, motion: str | None = None) -> list[str]:
    """What the envelope covers, and what the chart leaves out (README, "Rated chart"):
    lines for the CSV header, the figures and the report."""
    from ..charts.coverage import coverage_text, definition_labels, left_out_text

    lines = [f"envelope = lowest of: {coverage_text(chart, definition_labels(cfg))}"]
    if motion is not None:
        lines.append(f"this chart is the {motion} motion definition alone (crane-chart sweep "
                     f"--motion {motion}); the default chart is load_chart.csv")
    elif left_out_text(cfg):
        lines.append(f"not covered (chart.covered_motions leaves out): {left_out_text(cfg)}")
    return lines


def column_note(heads: dict) -> str:
    """'luffing up columns: full range, start at R; luffing down columns: ...' (the
    definitions behind each luffing column of the rated chart, per direction)."""
    per = {}
    for stem, text in heads.items():
        if stem in ("static", "envelope") or " (" not in text:
            continue
        per.setdefault(text.split(" in ", 1)[0], text.split(" (", 1)[1].rstrip(")"))
    if not per:
        return ""
    return ("each luffing column is the lowest of its definitions at that speed: "
            + "; ".join(f"{k}: {v}" for k, v in per.items()))


def load_chart_plot(cfg, chart: pd.DataFrame, motion: str | None = None, scale: str = "auto",
                    provenance: dict | None = None):
    """``load_chart.png``: capacity over the radius, every curve, flagged points marked;
    ``provenance``: the stamp's (:func:`~flexcrane_cli.io.layout.provenance`)."""
    from ..charts.chart import rating_basis
    from ..charts.coverage import ABOVE_STATIC_NOTE, above_static
    from ..charts.load_case_basis import short_words
    from .figures import load_chart_figure

    basis = rating_basis(cfg.chart)
    plotted = chart.replace([np.inf, -np.inf], np.nan)
    lines = [basis["text"], *coverage_lines(cfg, chart, motion)]
    lines += [short_words(cfg)] if short_words(cfg) else []
    lines += [ABOVE_STATIC_NOTE] if above_static(plotted) else []
    note = "\n".join(lines)  # wrapped to the figure's width by io.layout
    return load_chart_figure(plotted, dict(_provenance(chart, provenance),
                                           crane_name=_crane_title(cfg, motion),
                                           rating_note=note,
                                           rated_label=basis["envelope_label"],
                                           gravity_m_s2=cfg.gravity_m_s2,
                                           flag_notes=flag_notes(cfg)), scale=scale)


def rated_chart_files(cfg, chart: pd.DataFrame, motion: str | None = None,
                      provenance: dict | None = None) -> tuple[str, object]:
    """``rated_chart.csv`` (text: '#' header lines, then the table) and ``rated_chart.png``
    from one rated table; ``provenance``: the stamp's (boom, config and its hash)."""
    from .figures import rated_chart_figure

    text, table, meta = _rated_parts(cfg, chart, motion, provenance)
    return text, rated_chart_figure(table, meta)


def rated_chart_text(cfg, chart: pd.DataFrame, motion: str | None = None,
                     provenance: dict | None = None) -> str:
    """``rated_chart.csv`` alone (:func:`rated_chart_files` without its figure)."""
    return _rated_parts(cfg, chart, motion, provenance)[0]


def rated_chart_plot(cfg, chart: pd.DataFrame, motion: str | None = None,
                     provenance: dict | None = None):
    """``rated_chart.png`` alone (:func:`rated_chart_files`' figure)."""
    return rated_chart_files(cfg, chart, motion, provenance)[1]


def _rated_parts(cfg, chart: pd.DataFrame, motion: str | None, provenance: dict | None):
    """(rated_chart.csv's text, the rated table, the figure's meta)."""
    from ..charts.chart import (CAPPED_NOTE, STEP_RULE, boom_text, rated_chart,
                                rated_configurations, rating_basis)
    from ..charts.coverage import definition_labels

    basis = rating_basis(cfg.chart, load_cases=cfg)
    notes = flag_notes(cfg)
    labels = definition_labels(cfg)
    plotted = chart.replace([np.inf, -np.inf], np.nan)
    table = with_boom_positions(rated_chart(plotted, cfg.gravity_m_s2,
                                            cfg.chart.structural_limit_kN, labels), cfg)
    heads = {stem: text for stem, text, _ in rated_configurations(plotted, labels)}
    covers = coverage_lines(cfg, chart, motion)
    capped = [CAPPED_NOTE] if any(table["capped_at_static"].astype(str).str.len() > 0) else []
    prov = _provenance(chart, provenance)
    meta = dict(prov, crane_name=_crane_title(cfg, motion), rating_note=basis["text"],
                step_rule=STEP_RULE, configurations=heads, flag_notes=notes, coverage=covers,
                column_note=column_note(heads), capped_note=capped[0] if capped else "",
                boom_note=BOOM_POSITION_NOTE)
    header = [f"{cfg.name}: rated loads per radius (m) and configuration, in t (the mass whose "
              f"weight is the rated load, g = {cfg.gravity_m_s2:g} m/s^2) and kN",
              f"boom: {boom_text(cfg, prov.get('rigid', False))}",
              f"rating basis: {basis['text']}", *covers, STEP_RULE, BOOM_POSITION_NOTE,
              "configurations: " + "; ".join(f"{k} = {v}" for k, v in heads.items()),
              *capped,
              "flags: model-validity flags of the chart points behind the values: "
              + "; ".join(f"{k} = {v}" for k, v in notes.items())]
    text = "".join(f"# {line}\n" for line in header)
    text += table.to_csv(index=False, float_format="%.6g", lineterminator="\n")
    return text, table, meta


#: What the boom columns of rated_chart.csv/png are (docs/lift_planning.md §5).
BOOM_POSITION_NOTE = ("boom_angle_deg, hook_height_m: the boom's angle at R and the height of the "
                      "boom head above the ground (jack contacts), undeformed boom: the hook hangs "
                      "below it by the hook block and the rope")


def with_boom_positions(table, cfg):
    """The rated chart ``table`` (radius rows) with ``boom_angle_deg`` and ``hook_height_m``
    after the radii (a manufacturer's table prints them beside every value)."""
    from ..geometry.boom_positions import boom_positions
    from ..geometry.linkage import CraneGeometry

    pos = boom_positions(CraneGeometry.from_config(cfg), table["radius_m"].to_numpy(float))
    out = table.copy()
    at = list(out.columns).index("from_radius_m") + 1 if "from_radius_m" in out else 1
    out.insert(at, "boom_angle_deg", pos["boom_angle_deg"])
    out.insert(at + 1, "hook_height_m", pos["hook_height_m"])
    return out
