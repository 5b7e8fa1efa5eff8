"""What load case a chart covers (docs/load_cases.md §5): the wind speed, the stand's slope and
the hoisting case, in words for the rated chart's basis, the manifest and the report.

A chart of a config without wind and slope (or with both 0) is for still air on level ground
with the load hanging: its basis text stays as it was (no clause), so that such charts are
reproduced bit for bit; the manifest and the report state the case in every chart."""
from __future__ import annotations

from ..model.load_cases import GUST_RISE_S

#: the hoisting case of every luffing chart: the load hangs clear of the ground
HOISTING_CASE = ("load hanging clear of the ground (lifting it off is not charted here: "
                 "crane-chart simulate --motion lift_off)")


def load_case_values(cfg) -> dict:
    """The load case of a config: wind speed (m/s), slope (%), its direction (deg), the hoist."""
    w, gr, h = getattr(cfg, "wind", None), getattr(cfg, "ground", None), getattr(cfg, "hoist", None)
    out = dict(wind_speed_m_s=float(w.speed_m_s) if w is not None else 0.0,
               gust_rise_s=GUST_RISE_S,
               tilt_percent=float(gr.tilt_percent) if gr is not None else 0.0,
               tilt_direction_deg=float(gr.tilt_direction_deg) if gr is not None else 0.0,
               hoisting=HOISTING_CASE)
    if h is not None:
        out["hoist"] = dict(hook_speed_m_s=h.hook_speed_m_s,
                            rope_axial_stiffness_N=h.rope_axial_stiffness_N,
                            parts_of_line=h.parts_of_line)
    return out


def load_case_words(cfg) -> str:
    """The load case in one line: wind, slope and hoisting case (always all three)."""
    v = load_case_values(cfg)
    wind = (f"in-service wind {v['wind_speed_m_s']:g} m/s in the boom plane pushing the load "
            f"outward (steady for the static curve, a (1 - cos) gust over {GUST_RISE_S:g} s for "
            f"the dynamic curves)" if v["wind_speed_m_s"] > 0 else "still air")
    tilt = "level stand"
    if v["tilt_percent"] > 0:
        tilt = f"stand {v['tilt_percent']:g} % out of level toward the load"
        if getattr(cfg, "footprint", None) is not None:
            tilt += f" (slewing sectors: falling toward {v['tilt_direction_deg']:g} deg in plan)"
    return f"{wind}; {tilt}; {HOISTING_CASE}"


def short_words(cfg) -> str:
    """The load case in a figure's title line ('' for still air on level ground)."""
    v = load_case_values(cfg)
    if v["wind_speed_m_s"] == 0 and v["tilt_percent"] == 0:
        return ""
    wind = f"wind {v['wind_speed_m_s']:g} m/s" if v["wind_speed_m_s"] > 0 else "still air"
    tilt = (f"stand {v['tilt_percent']:g} % out of level" if v["tilt_percent"] > 0
            else "level stand")
    return f"{wind}, {tilt}, load hanging"


def basis_clause(cfg) -> str:
    """'' for still air on level ground (the basis text as before), else '; load case: ...'."""
    v = load_case_values(cfg)
    if v["wind_speed_m_s"] == 0 and v["tilt_percent"] == 0:
        return ""
    return f"; load case: {load_case_words(cfg)}"
