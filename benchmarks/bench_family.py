"""Family sweep on the local process pool vs a 2-worker dask LocalCluster (docs/dask.md).

The example family configs/coles930_family.yaml (6 made-up COLES 930 variants) x 2 directions
x 2 motion times = 24 chart curves, the config's radii and tolerance, run back to back:
  1. local process pool, 2 workers (``--jobs 2``);
  2. dask LocalCluster, 2 worker processes x 1 thread (``--scheduler``).
Prints wall time, simulations and whether the CSVs are byte-identical. Not a test.

Run: python benchmarks/bench_family.py [--radii 6,12]   (needs dask[distributed])
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from flexcrane_cli.run.sweep import run_sweep

REPO = Path(__file__).resolve().parents[1]
FAMILY = REPO / "configs" / "coles930_family.yaml"


def _run(out: Path, **engine) -> tuple[float, int]:
    import json

    radii = None
    if "--radii" in sys.argv:
        radii = [float(r) for r in sys.argv[sys.argv.index("--radii") + 1].split(",")]
    t0 = time.perf_counter()
    code = run_sweep([FAMILY], radii=radii, out=out, quiet=True, echo=lambda *_: None, err=print,
                     times=[30.0, 10.0], directions=["up", "down"], **engine)
    wall = time.perf_counter() - t0
    assert code == 0, f"sweep failed ({code})"
    sims = sum(json.loads(p.read_text())["n_simulations"] for p in out.rglob("manifest.json"))
    return wall, sims


def _csvs(root: Path) -> dict:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*.csv"))}


def main() -> None:
    from distributed import LocalCluster

    with tempfile.TemporaryDirectory() as tmp:
        a, b = Path(tmp) / "local", Path(tmp) / "dask"
        wall_local, sims_local = _run(a, jobs=2)
        print(f"local process pool, 2 workers : {wall_local:7.1f} s wall, {sims_local} simulations")
        t0 = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:
            start = time.perf_counter() - t0
            wall_dask, sims_dask = _run(b, scheduler=cluster.scheduler_address)
        print(f"dask LocalCluster, 2 workers  : {wall_dask:7.1f} s wall, {sims_dask} simulations "
              f"(+ {start:.1f} s cluster start-up)")
        print(f"ratio dask / local: {wall_dask / wall_local:.2f}; CSVs byte-identical: "
              f"{_csvs(a) == _csvs(b)}")


if __name__ == "__main__":
    main()
