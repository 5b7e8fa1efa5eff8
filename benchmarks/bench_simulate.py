"""Wall time and right-hand-side evaluations of `simulate` on the default COLES 930.

Run: python benchmarks/bench_simulate.py   (prints a table; not a test)
"""
from __future__ import annotations

import time

from flexcrane_cli.config import load_config
from flexcrane_cli.model import build_model
from flexcrane_cli.simulate import settings_from_config, simulate


def main(repeats: int = 3) -> None:
    cfg = load_config(None)
    t0 = time.perf_counter()
    model = build_model(cfg)
    print(f"build_model (FE assembly, modes, invariants): {time.perf_counter() - t0:.3f} s")
    print(f"{'T [s]':>6} {'dir':>5} {'wall [s]':>9} {'rhs':>7} {'peak F_p [kN]':>14} "
          f"{'tight tol':>10} {'change':>9}")
    for T in (10.0, 30.0):
        for direction in ("up", "down"):
            st = settings_from_config(cfg, motion_time_s=T, direction=direction, load_kN=32.4)
            best = float("inf")
            for _ in range(repeats):
                t0 = time.perf_counter()
                res = simulate(model, st)
                best = min(best, time.perf_counter() - t0)
            tight = simulate(model, settings_from_config(
                cfg, motion_time_s=T, direction=direction, load_kN=32.4,
                rtol=cfg.solver.rtol / 2, atol=cfg.solver.atol / 2))
            p, pt = res.piston_force_N.max(), tight.piston_force_N.max()
            print(f"{T:6.0f} {direction:>5} {best:9.3f} {res.n_rhs:7d} {p / 1e3:14.3f} "
                  f"{pt / 1e3:10.3f} {abs(p - pt) / pt:9.1e}")


if __name__ == "__main__":
    main()
