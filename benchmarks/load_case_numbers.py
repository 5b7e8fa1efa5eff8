"""The COLES 930 load-case table of docs/load_cases.md §7: static tipping loads (rigid closed
form) in still air, at 9.8 and 13.9 m/s, on a 1 % slope and both, and the exact rigid chart of
the 10 s up motion (gust) in still air and at 13.9 m/s. Run: python benchmarks/load_case_numbers.py
(a few seconds); tests/test_load_case_doc.py checks the table against the same functions."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import yaml

from flexcrane_cli.charts.tipping import rigid_tipping_loads_kN, static_tipping_load_N
from flexcrane_cli.config.reading import parse_config
from flexcrane_cli.dynamics.simulate import settings_from_config
from flexcrane_cli.model.crane import build_model

RADII = (4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 17.0)
#: column heading -> (wind speed m/s, tilt %, what)
COLUMNS = {"still, level": (0.0, 0.0, "static"), "9.8 m/s": (9.8, 0.0, "static"),
           "13.9 m/s": (13.9, 0.0, "static"), "1 % slope": (0.0, 1.0, "static"),
           "9.8 m/s, 1 %": (9.8, 1.0, "static"),
           "rigid 10 s up, still": (0.0, 0.0, "rigid 10 s up"),
           "rigid 10 s up, 13.9 m/s": (13.9, 0.0, "rigid 10 s up")}


def column(speed_m_s: float, tilt_percent: float, what: str, radii=RADII) -> np.ndarray:
    base = yaml.safe_load((Path(__file__).resolve().parents[1] / "configs" / "coles930.yaml").read_text())
    d = copy.deepcopy(base)
    d["wind"]["speed_m_s"], d["ground"]["tilt_percent"] = speed_m_s, tilt_percent
    cfg = parse_config(d)
    model = build_model(cfg, rigid=True)
    r = np.asarray(radii, float)
    if what == "static":
        return static_tipping_load_N(model, model.geometry.theta_at_radius(r)) / 1e3
    st = settings_from_config(cfg, motion_time_s=10.0, direction="up")
    return rigid_tipping_loads_kN(model, st, r)


if __name__ == "__main__":
    cols = {k: column(*v) for k, v in COLUMNS.items()}
    print("| R (m) | " + " | ".join(cols) + " |")
    print("|---" * (len(cols) + 1) + "|")
    for i, r in enumerate(RADII):
        print(f"| {r:g} | " + " | ".join(f"{c[i]:.1f}" for c in cols.values()) + " |")
