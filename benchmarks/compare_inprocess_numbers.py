"""The in-process numbers of issue 22's round 2 against a baseline revision: section
properties, FE matrices and mass cloud, the K_G parts, the reduced boom, the polynomial
operator, full ``simulate`` histories (T = 10 s up and down, compiled and scipy engines, rigid)
and the buckling ratio of the default COLES 930 and configs/demo_rear_pull.yaml
(docs/speed.md, "Issue 22, round 2: in process").

Run: python benchmarks/compare_inprocess_numbers.py [--baseline REV]   (about a minute; not a test)

Computes everything with the baseline tree (``git archive REV``, default e3dc56b, in a
temporary folder) and with this tree, and prints every array that is not bit-identical with
max|difference| / max|reference| (per column for the histories), then the worst.
"""
from __future__ import annotations

import io
import os
import pickle
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def compute() -> dict:
    from dataclasses import replace

    from flexcrane_cli.config.reading import load_config
    from flexcrane_cli.dynamics import modal
    from flexcrane_cli.dynamics.equations import _second_order_operator
    from flexcrane_cli.dynamics.simulate import settings_from_config, simulate
    from flexcrane_cli.model.beam import geometric_stiffness
    from flexcrane_cli.model.crane import build_model
    from flexcrane_cli.model.sections import (
        lateral_section_properties,
        section_properties,
    )

    out = {}
    rng = np.random.default_rng(1)
    h, b = rng.uniform(0.3, 1.2, 50), rng.uniform(0.3, 1.0, 50)
    for shape in ("octagonal_box", "box"):
        out[f"sec_{shape}"] = np.array(section_properties(shape, h, b, 0.008, 0.07))
        out[f"lat_{shape}"] = np.array(lateral_section_properties(shape, h, b, 0.008, 0.07))
    for name in (None, str(ROOT / "configs/demo_rear_pull.yaml")):
        cfg = load_config(name)
        tag = "default" if name is None else "demo"
        model = build_model(cfg)
        fe = model.boom.fe
        out[f"{tag}_M"], out[f"{tag}_K"] = fe.mass, fe.stiffness
        out[f"{tag}_cs"], out[f"{tag}_cm"], out[f"{tag}_cS"] = fe.cloud_s, fe.cloud_m, fe.cloud_S
        for k, G in enumerate(modal.axial_force_parts(fe)):
            out[f"{tag}_G{k}"] = G
        out[f"{tag}_KGlin"] = geometric_stiffness(fe, lambda s: 1e5 * (1 + np.asarray(s) ** 2))
        for k, v in model.boom.__dict__.items():
            if isinstance(v, np.ndarray):
                out[f"{tag}_boom_{k}"] = v
        op = _second_order_operator(model.boom, model.geometry.tip_station)
        out[f"{tag}_W"], out[f"{tag}_abc"] = op.W, np.array([op.a, op.b, op.c])
        op2 = _second_order_operator(model.boom, model.geometry.tip_station, 3300.0)
        out[f"{tag}_W2"] = op2.W
        for d in ("up", "down"):
            st = settings_from_config(cfg, motion_time_s=10.0, direction=d)
            df = simulate(model, st).to_dataframe()
            out[f"{tag}_{d}_df"] = df.to_numpy(float); out[f"{tag}_{d}_cols"] = list(df.columns)
        st = replace(settings_from_config(cfg, motion_time_s=10.0), engine="scipy")
        out[f"{tag}_scipy_df"] = simulate(model, st).to_dataframe().to_numpy(float)
        rigid = model.as_rigid()
        out[f"{tag}_rigid_df"] = simulate(rigid, settings_from_config(cfg, motion_time_s=10.0)).to_dataframe().to_numpy(float)
        th = np.linspace(-0.2, 1.3, 301); thd = np.linspace(-0.3, 0.3, 301); ax = np.linspace(-8e5, 2e5, 301)
        out[f"{tag}_bratio"] = modal.buckling_ratio_history(model, th, thd, ax)
        out[f"{tag}_bexceed"] = modal.buckling_exceeds(model, th, thd, ax, 0.05)
        out[f"{tag}_blf"] = modal.buckling_load_factors(model, th, 1000.0)

    return out


def compare(ref: dict, out: dict) -> float:
    worst = 0.0
    for k, v in ref.items():
        w = out[k]
        if isinstance(v, list):
            assert v == w, k; continue
        v, w = np.asarray(v), np.asarray(w)
        if v.shape != w.shape:
            print("SHAPE", k, v.shape, w.shape); worst = np.inf; continue
        if v.dtype == bool or v.dtype.kind == "i":
            ok = np.array_equal(v, w); print(f"{k:28s} {'equal' if ok else 'DIFF'}") if not ok else None
            if not ok: worst = np.inf
            continue
        if v.ndim == 2 and k.endswith("_df"):  # per column: max|diff| / max|ref column|
            cols = ref.get(k.replace("_df", "_cols")) or ref.get(k.split("_")[0] + "_up_cols")
            for j in range(v.shape[1]):
                sc = np.nanmax(np.abs(v[:, j])) or 1.0
                dj = np.nanmax(np.abs(v[:, j] - w[:, j])) / sc
                worst = max(worst, dj)
                if dj > 0: print(f"{k:20s} {cols[j] if cols and j < len(cols) else j!s:24s} {dj:.2e}")
            continue
        fin = np.isfinite(v)
        assert np.array_equal(fin, np.isfinite(w)), k
        scale = np.abs(v[fin]).max() if fin.any() else 1.0
        d = np.abs(v[fin] - w[fin]).max() / scale if fin.any() and scale > 0 else 0.0
        worst = max(worst, d)
        if d > 0: print(f"{k:28s} max|diff|/max|ref| = {d:.2e}")
    return worst


def main() -> None:
    if len(sys.argv) > 2 and sys.argv[1] == "--dump":
        with open(sys.argv[2], "wb") as f:
            pickle.dump(compute(), f)
        return
    rev = sys.argv[sys.argv.index("--baseline") + 1] if "--baseline" in sys.argv else "e3dc56b"
    with tempfile.TemporaryDirectory() as tmp:
        data = subprocess.run(["git", "-C", str(ROOT), "archive", rev], check=True,
                              capture_output=True).stdout
        with tarfile.open(fileobj=io.BytesIO(data)) as tar:
            tar.extractall(Path(tmp) / "tree", filter="data")
        dump = Path(tmp) / "ref.pkl"
        env = dict(os.environ, PYTHONPATH=str(Path(tmp) / "tree"), MPLBACKEND="Agg")
        subprocess.run([sys.executable, "-P", __file__, "--dump", str(dump)], env=env, check=True)
        with open(dump, "rb") as f:
            ref = pickle.load(f)
    worst = compare(ref, compute())
    print(f"worst max|difference| / max|reference| over all arrays: {worst:.2e}")


if __name__ == "__main__":
    main()
