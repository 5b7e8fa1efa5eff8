"""What a chart covers: the motion definitions and motion times behind its envelope and its
rated columns (docs/operator_motions.md, "What the default chart covers").

``crane-chart sweep`` computes every definition of ``chart.covered_motions`` for every motion
time; ``--motion X`` one definition alone. The labels are made from the curves that were
actually computed (the rows of the chart), so they cannot claim a motion that was not run.
"""
from __future__ import annotations

import numpy as np

from ..dynamics.motion import MOTION_DIRECTION, MOTION_KINDS

#: Short names of the definitions in labels (the LMI stop adds its ramp, :func:`definition_labels`).
DEFINITION_LABEL = {"full": "full range", "from_radius": "start at R", "to_radius": "stop at R",
                    "lmi_stop": "LMI stop"}


def definition_labels(cfg=None) -> dict[str, str]:
    """Label of every motion definition; the LMI stop with the config's cut-off ramp."""
    out = dict(DEFINITION_LABEL)
    op = getattr(cfg, "operator_motions", None)
    if op is not None:
        out["lmi_stop"] = f"LMI stop {op.lmi_stop_ramp_s:g} s"
    return out


def chart_definitions(cfg, motion: str | None = None) -> list[str]:
    """The definitions a sweep computes: ``motion`` alone, or (None, the default chart) every
    one of ``chart.covered_motions`` in the order of :data:`MOTION_KINDS` whose direction the
    chart luffs in (``motion.directions``)."""
    if motion is not None:
        return [motion]
    covered = set(cfg.chart.covered_motions)
    return [m for m in MOTION_KINDS if m in covered and definition_directions(cfg, m)]


def definition_directions(cfg, kind: str, alone: bool = False) -> list[str]:
    """The directions a definition runs in on the chart: the full range in every direction of
    ``motion.directions``; an operator motion in its own direction, if the chart luffs that way
    (or ``alone``: ``--motion`` asks for that definition by itself)."""
    if kind == "full":
        return list(cfg.motion.directions)
    d = MOTION_DIRECTION[kind]
    return [d] if alone or d in cfg.motion.directions else []


def motion_of(rows: pd.DataFrame) -> pd.Series:
    """The motion definition of each chart row ('full' for a dynamic row of a chart written
    before the column existed, '' for the other curves)."""
    import pandas as pd  # not at import: `crane-chart validate` plans without pandas

    if "motion" in rows:
        m = rows["motion"].fillna("").astype(str).replace("nan", "")
    else:
        m = pd.Series("", index=rows.index)
    return m.where((m != "") | (rows["curve"] != "dynamic"), "full")


def curves_of(chart: pd.DataFrame) -> list[tuple[str, str, float]]:
    """(definition, direction, motion time) of every dynamic curve of a chart."""
    dyn = chart[chart.curve == "dynamic"]
    keys = {(m, str(d), float(T)) for m, d, T in zip(motion_of(dyn), dyn.direction, dyn.motion_time_s)}
    order = {m: i for i, m in enumerate(MOTION_KINDS)}
    return sorted(keys, key=lambda k: (order.get(k[0], 99), k[1] != "up", -k[2]))


def times_text(times) -> str:
    """[30, 10] -> '30 s and 10 s'."""
    t = [f"{x:g} s" for x in sorted(set(float(v) for v in times), reverse=True)]
    return t[0] if len(t) == 1 else ", ".join(t[:-1]) + " and " + t[-1]


def _directions_text(dirs) -> str:
    return "/".join(d for d in ("up", "down") if d in dirs)


def definitions_text(curves, labels=None, with_direction: bool = True) -> str:
    """The definitions of a set of curves: 'full range, start at R, stop at R, LMI stop 0.3 s'
    (with a definition's times when they are not those of all curves, and with the full
    range's direction when it does not run both ways and ``with_direction``)."""
    labels = labels or DEFINITION_LABEL
    all_times = {T for _, _, T in curves}
    out = []
    for m in dict.fromkeys(k for k, _, _ in curves):
        dirs = {d for k, d, _ in curves if k == m}
        times = {T for k, _, T in curves if k == m}
        text = labels.get(m, m)
        if m == "full" and dirs != {"up", "down"} and with_direction:
            text += f" {_directions_text(dirs)}"
        if times != all_times:
            text += f" ({times_text(times)})"
        out.append(text)
    return ", ".join(out)


def coverage_text(chart: pd.DataFrame, labels=None) -> str:
    """What the envelope is the lowest of: 'static; luffing up/down in 30 s and 10 s: full
    range, start at R, stop at R, LMI stop 0.3 s' (or 'static only')."""
    curves = curves_of(chart)
    slewing = _slewing_text(chart)
    if not curves:
        return "static only" + slewing
    dirs = {d for _, d, _ in curves}
    return (f"static; luffing {_directions_text(dirs)} in {times_text(T for _, _, T in curves)}: "
            f"{definitions_text(curves, labels, with_direction=len(dirs) > 1)}{slewing}")


def _slewing_text(chart: pd.DataFrame) -> str:
    """'; slewing over 0..90 deg at rest and in 20 s and 10 s' when the chart holds the slewing
    motion's rows (``sweep --slew-motion``, docs/slewing_motion.md), else ''."""
    if "curve" not in chart:
        return ""
    rest = chart[chart.curve == "slewing_static"]
    moving = chart[chart.curve == "slewing"]
    if rest.empty and moving.empty:
        return ""
    what = (rest if len(rest) else moving).direction.iloc[0]
    parts = ["at rest"] if len(rest) else []
    if len(moving):
        parts.append(f"in {times_text(moving.motion_time_s.astype(float))}")
    return f"; slewing {what} {' and '.join(parts)}"


def left_out_text(cfg) -> str:
    """What the default chart leaves out ('' when nothing): the definitions that
    ``chart.covered_motions`` does not list, and a direction ``motion.directions`` (or
    ``--directions``) does not list."""
    labels = definition_labels(cfg)
    parts = [f"{labels[m]} ({m})" for m in MOTION_KINDS if m not in set(cfg.chart.covered_motions)]
    parts += [f"every luffing {d} motion (motion.directions: {', '.join(cfg.motion.directions)})"
              for d in ("up", "down") if d not in cfg.motion.directions]
    return ", ".join(parts)


def lowest_per_radius(rows: pd.DataFrame) -> pd.DataFrame:
    """One row per radius: the row of the lowest tipping load (the first on a tie)."""
    import pandas as pd
    rows = rows.assign(_r=rows.radius_m.astype(float).round(9),
                       _w=pd.to_numeric(rows.tipping_load_kN, errors="coerce").astype(float))
    keep = []
    for _, at in rows.groupby("_r", sort=True):
        w = at._w.to_numpy()
        keep.append(at.index[int(np.nanargmin(w))] if np.isfinite(w).any() else at.index[0])
    return rows.loc[keep].drop(columns=["_r", "_w"])


#: Load chart note where a dynamic curve lies above the static one (README "Load charts").
ABOVE_STATIC_NOTE = ("a dynamic point above the static curve is no capacity: the load must also "
                     "be held at rest at R (the rated chart caps it at static)")


def above_static(chart: pd.DataFrame) -> bool:
    """Does any dynamic chart point lie above the static tipping load at its radius?"""
    st = chart[chart.curve == "static"].assign(_r=lambda d: d.radius_m.astype(float).round(9))
    static = st.set_index("_r").tipping_load_kN.astype(float)
    dyn = chart[chart.curve == "dynamic"]
    at = static.reindex(dyn.radius_m.astype(float).round(9)).to_numpy()
    return bool(np.any(dyn.tipping_load_kN.astype(float).to_numpy() > at))
