"""``crane-chart sweep``: load charts for one or more cranes, in parallel, written atomically.

Each config gives one chart task per motion time and direction; all tasks of all configs go
to one executor. A config whose YAML is invalid or whose simulation fails is reported by name;
the others still finish. Exit code 0 only if every chart was made (and, with --check, matches).
"""
from __future__ import annotations

import hashlib
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__
from .chart import assemble_chart, chart_tasks, compare_charts, run_task_safely, with_overrides
from .config import BUILTIN_NAME, ConfigError
from .executor import make_executor
from .output import OutputError, StagedOutput, ensure_writable_dir


def _config_hash(path) -> str:
    if path is None:
        from importlib import resources

        data = resources.files("flexcrane_cli.data").joinpath(f"{BUILTIN_NAME}.yaml").read_bytes()
    else:
        data = Path(path).read_bytes()
    return hashlib.sha256(data).hexdigest()


class _Progress:
    """A rich progress bar on a terminal; plain log lines otherwise or when quiet."""

    def __init__(self, total: int, quiet: bool, echo):
        self.quiet, self.echo, self.total, self.done = quiet, echo, total, 0
        self.bar = None
        if not quiet and sys.stderr.isatty():
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(),
                                transient=True)
            self.bar.start()
            self.task = self.bar.add_task("load charts", total=total)

    def step(self, text: str):
        self.done += 1
        if self.bar is not None:
            self.bar.update(self.task, advance=1, description=text)
        elif not self.quiet:
            self.echo(f"[{self.done}/{self.total}] {text}")

    def close(self):
        if self.bar is not None:
            self.bar.stop()


def run_sweep(paths, times=None, directions=None, radii=None, tolerance_kN=None, jobs=None,
              rigid=False, out=Path("charts"), check=None, quiet=False, echo=print, err=print,
              slew=None, scheduler=None) -> int:
    from . import family, sector_chart
    t_start = time.perf_counter()
    ok = True
    crane = []  # (name, path, cfg, tasks)
    names = set()
    inputs = family.sweep_inputs(paths)  # a family file: one input per member
    for inp in inputs:
        name, path = inp.name, inp.path
        try:
            if name in names:
                raise ConfigError([f"two configs share the name '{name}' (output folder)"], str(path))
            names.add(name)
            cfg = inp.load()
            cfg = with_overrides(cfg, times, directions, radii, tolerance_kN)
            tasks = chart_tasks(cfg, rigid) + sector_chart.sweep_tasks(cfg, slew, rigid)
            target = ensure_writable_dir(Path(out) / name)
        except (ConfigError, OutputError) as exc:
            for line in str(exc).splitlines():
                err(f"{name}: {line}")
            ok = False
            continue
        crane.append((name, path, cfg, tasks, target))
    if not crane:
        return 2
    flat = [(ci, t) for ci, c in enumerate(crane) for t in c[3]]
    # longest motions first: better balance over the workers
    order = sorted(range(len(flat)), key=lambda k: -flat[k][1].motion_time_s)
    executor = make_executor(jobs, scheduler)
    progress = _Progress(len(flat), quiet, echo)
    results = [None] * len(flat)
    try:
        for k, res in executor.run(sector_chart.TaskRunner(run_task_safely), [flat[i][1] for i in order]):
            i = order[k]
            results[i] = res
            name = crane[flat[i][0]][0]
            if "error" in res:
                progress.step(f"{name}: {res['label']} FAILED")
            else:
                progress.step(f"{name}: {res['label']} done in {res['wall_s']:.1f} s "
                              f"({res['n_simulations']} simulations)")
    finally:
        progress.close()
    charts = {}
    for ci, (name, path, cfg, tasks, target) in enumerate(crane):
        mine = [results[i] for i, (c, _) in enumerate(flat) if c == ci]
        mine, sectors = sector_chart.split(mine)
        tasks, sector_tasks = sector_chart.split_tasks(tasks)
        failed = [r for r in mine if "error" in r]
        if failed:
            for r in failed:
                err(f"{name}: {r['label']}: {r['error']}")
            ok = False
            continue
        rows = [row for r in mine for row in r["rows"]]
        chart = assemble_chart(cfg, rows)
        n_sims = sum(r["n_simulations"] for r in mine)
        brackets = chart.loc[chart.curve == "dynamic", "bracket_kN"].astype(float)
        manifest = dict(
            config=str(path) if path is not None else f"<built-in {BUILTIN_NAME}>",
            config_sha256=_config_hash(path), crane=cfg.name, package_version=__version__,
            settings=dict(motion_times_s=sorted({t.motion_time_s for t in tasks}, reverse=True),
                          directions=sorted({t.direction for t in tasks}, reverse=True),
                          radii_m=list(tasks[0].radii_m), tolerance_kN=tasks[0].tolerance_kN,
                          rigid=rigid, safety_factor=cfg.chart.safety_factor,
                          stability_percent=cfg.chart.stability_percent,
                          structural_limit_kN=cfg.chart.structural_limit_kN,
                          solver=cfg.solver.model_dump()),
            n_simulations=n_sims, wall_time_s=round(time.perf_counter() - t_start, 2),
            largest_bracket_kN=float(brackets.max()) if len(brackets) else 0.0,
            tasks=[{k: r[k] for k in ("label", "n_simulations", "n_batches")} | {"wall_s": round(r["wall_s"], 2)}
                   for r in mine])
        if check is not None:
            stored_path = Path(check) / name / "load_chart.csv"
            if not stored_path.exists():
                err(f"{name}: --check: no stored chart at {stored_path}")
                ok = False
            else:
                problems = compare_charts(chart, pd.read_csv(stored_path, keep_default_na=False,
                                                            na_values=[""]),
                                          max(tasks[0].tolerance_kN * 2, 0.2))
                for p in problems[:20]:
                    err(f"{name}: --check: {p}")
                if problems:
                    err(f"{name}: --check: {len(problems)} differences beyond tolerance")
                    ok = False
                else:
                    echo(f"{name}: matches {stored_path}")
        _write(target, chart, manifest, cfg, sector_chart.writer(
            cfg, sector_tasks, sectors, manifest))
        _print_chart(echo, name, chart, manifest, target, quiet)
        charts[name] = (chart, cfg)
    ok = family.write_family_summaries(out, inputs, charts, err) and ok
    return 0 if ok else 1


def _write(target: Path, chart: pd.DataFrame, manifest: dict, cfg, extra=None) -> None:
    from .plots import load_chart_figure

    ch = cfg.chart
    note = (f"tipping load x {ch.stability_percent:g} %" if ch.stability_percent is not None
            else f"tipping load / {ch.safety_factor:g}")
    if ch.structural_limit_kN is not None:
        note += f", max {ch.structural_limit_kN:g} kN"
    fig = load_chart_figure(chart.replace([np.inf, -np.inf], np.nan),
                            dict(crane_name=cfg.name, rating_note=note))
    with StagedOutput(target) as stage:
        stage.write_csv("load_chart.csv", chart, float_format="%.6g")
        stage.save_figure("load_chart.png", fig)
        if extra is not None:  # e.g. the slewing-sector chart, published with the others
            extra(stage)
        stage.write_json("manifest.json", manifest)


def _print_chart(echo, name, chart, manifest, target, quiet):
    if quiet:
        return
    env = chart[chart.curve == "envelope"]
    echo(f"{name}: {manifest['crane']}: envelope tipping and rated loads")
    echo("  radius_m  tipping_kN  rated_kN  governing")
    for _, r in env.iterrows():
        echo(f"  {r.radius_m:8.2f}  {r.tipping_load_kN:10.2f}  {r.rated_load_kN:8.2f}  {r.governing_curve}")
    echo(f"  {manifest['n_simulations']} simulations, {manifest['wall_time_s']:.1f} s; "
         f"wrote {target}/load_chart.csv, load_chart.png, manifest.json")
