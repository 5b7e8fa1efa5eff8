"""Convergence of the second-order flexible chart points in the mesh and the mode set.

Dynamic tipping loads, T = 10 s up and down, radii 6–16 m, for 12 → 24 → 48 elements and
2 → 4 → 6 tip-span modes (each with the tip-force correction mode), printed as the largest
change between successive refinements. Run: python benchmarks/convergence_second_order.py
(not a test: about 20 tipping searches).
"""
from __future__ import annotations

import time

import numpy as np

from flexcrane_cli.config.reading import load_config
from flexcrane_cli.model.crane import build_model
from flexcrane_cli.dynamics.simulate import settings_from_config
from flexcrane_cli.charts.tipping import dynamic_tipping_loads, rigid_tipping_loads_kN

RADII = np.array([6.0, 8.0, 10.0, 12.0, 14.0, 16.0])


def _cfg(base, mesh=None, tip_modes=None):
    boom = base.boom
    upd = {}
    if mesh is not None:
        upd["elements_per_segment"] = list(mesh)
    if tip_modes is not None:
        upd["modes"] = boom.modes.model_copy(update={"bending_tip_span": tip_modes})
    return base.model_copy(update={"boom": boom.model_copy(update=upd)})


def chart_points(cfg, direction):
    model = build_model(cfg)
    st = settings_from_config(cfg, motion_time_s=10.0, direction=direction)
    guess = rigid_tipping_loads_kN(model.as_rigid(), st, RADII)
    pts = dynamic_tipping_loads(model, st, RADII, 0.02, guess)
    return np.array([p.tipping_load_kN for p in pts])


def main() -> None:
    base = load_config(None)
    studies = {"elements (12, 24, 48)": [_cfg(base, m) for m in ((2, 2, 8), (4, 4, 16), (8, 8, 32))],
               "tip-span modes (2, 4, 6)": [_cfg(base, tip_modes=k) for k in (2, 4, 6)]}
    for direction in ("up", "down"):
        for name, cfgs in studies.items():
            t0 = time.perf_counter()
            W = [chart_points(c, direction) for c in cfgs]
            ch = [np.max(np.abs(b - a) / b) for a, b in zip(W[:-1], W[1:])]
            print(f"{direction:>4} {name:26s} loads at {RADII.tolist()} m:")
            for w in W:
                print("      " + " ".join(f"{v:8.2f}" for v in w))
            print("      max change per refinement: " + ", ".join(f"{c:.3%}" for c in ch)
                  + f"   ({time.perf_counter() - t0:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
