"""``crane-chart sweep``: load charts for one or more cranes, in parallel, written atomically.

Each config gives one chart task per motion time and direction; all tasks of all configs go
to one executor. A config whose YAML is invalid or whose simulation fails is reported by name;
the others still finish. Exit code 0 only if every chart was made (and, with --check, matches).
"""
from __future__ import annotations

import hashlib
import queue
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__
from .chart import (assemble_chart, chart_tasks, compare_charts, rating_basis, run_task_safely,
                    with_overrides)
from .config import BUILTIN_NAME, ConfigError, config_name, load_config
from .executor import ProcessExecutor, make_executor
from .output import OutputError, StagedOutput, ensure_writable_dir


#: Wall times of a sweep: written next to the manifest, ignored by git (.gitignore).
RUN_LOG_NAME = "run_log.json"


def _config_hash(path) -> str:
    if path is None:
        from importlib import resources

        data = resources.files("flexcrane_cli.data").joinpath(f"{BUILTIN_NAME}.yaml").read_bytes()
    else:
        data = Path(path).read_bytes()
    return hashlib.sha256(data).hexdigest()


class _Progress:
    """Sweep progress from the first second: a line (or a rich bar row) per chart curve when it
    starts, after every batched integration inside it and when it is done.

    Events come from the workers through a queue (:func:`chart.run_task`); :meth:`event` and
    :meth:`step` may be called from different threads."""

    def __init__(self, total: int, quiet: bool, echo):
        self.quiet, self.echo, self.total, self.done = quiet, echo, total, 0
        self.bar = None
        self.rows = {}
        self.lock = threading.Lock()
        if not quiet and sys.stderr.isatty():
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(TextColumn("{task.description}"), BarColumn(),
                                TextColumn("{task.fields[count]}"), TimeElapsedColumn(),
                                transient=True)
            self.bar.start()
            self.task = self.bar.add_task("load charts (curves done)", total=total, count=f"0/{total}")

    def event(self, ev: dict) -> None:
        """One progress event of a running chart curve."""
        if self.quiet:
            return
        name = f"{ev['tag']}: {ev['label']}"
        if ev["event"] == "start":
            what = "started"
        elif ev["event"] == "batch":
            what = (f"batch {ev['n_batches']} done, {ev['n_simulations']} simulations, "
                    f"{ev['elapsed_s']:.1f} s")
        else:
            what = f"checking model validity at the chart loads, {ev['elapsed_s']:.1f} s"
        with self.lock:
            if self.bar is not None:
                if name not in self.rows:
                    self.rows[name] = self.bar.add_task(name, total=None, count="")
                self.bar.update(self.rows[name], description=f"{name}: {what}")
            else:
                self.echo(f"  {name}: {what}")

    def step(self, text: str, name: str | None = None):
        with self.lock:
            self.done += 1
            if self.bar is not None:
                self.bar.update(self.task, advance=1, count=f"{self.done}/{self.total}")
                if name in self.rows:
                    self.bar.remove_task(self.rows.pop(name))
            elif not self.quiet:
                self.echo(f"[{self.done}/{self.total}] {text}")

    def close(self):
        if self.bar is not None:
            self.bar.stop()


def _progress_server_init(parent_pid: int) -> None:
    """In the progress queue's server process: leave Ctrl-C to the sweep, and exit when the
    sweep process is gone (a SIGKILL runs no finaliser), so it never outlives the run."""
    import os
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

    def watchdog():
        while os.getppid() == parent_pid:
            time.sleep(0.5)
        os._exit(0)

    threading.Thread(target=watchdog, daemon=True, name="parent-watchdog").start()


def _progress_channel(executor, n_tasks: int):
    """A queue the tasks can put progress events in, and its closer: a multiprocessing
    manager's queue when the tasks run in worker processes, an in-process queue otherwise."""
    if isinstance(executor, ProcessExecutor) and executor.jobs > 1 and n_tasks > 1:
        import os
        from multiprocessing.managers import SyncManager

        manager = SyncManager()
        manager.start(_progress_server_init, (os.getpid(),))
        return manager.Queue(), manager.shutdown
    return queue.Queue(), lambda: None


def _pump(q, progress: _Progress) -> None:
    """Forward progress events until the None sentinel (or until the queue is gone)."""
    while True:
        try:
            ev = q.get()
        except Exception:  # the manager went away (Ctrl-C): nothing more to show
            return
        if ev is None:
            return
        try:
            progress.event(ev)
        except Exception:  # progress output must never break a sweep
            pass


def run_sweep(paths, times=None, directions=None, radii=None, tolerance_kN=None, jobs=None,
              rigid=False, out=Path("charts"), check=None, quiet=False, echo=print, err=print,
              chart_scale="auto") -> int:
    t_start = time.perf_counter()
    ok = True
    crane = []  # (name, path, cfg, tasks)
    names = set()
    for path in paths:
        name = config_name(path)
        try:
            if name in names:
                raise ConfigError([f"two configs share the name '{name}' (output folder)"], str(path))
            names.add(name)
            cfg = load_config(path)
            cfg = with_overrides(cfg, times, directions, radii, tolerance_kN)
            tasks = chart_tasks(cfg, rigid)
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
    executor = make_executor(jobs)
    progress = _Progress(len(flat), quiet, echo)
    if not quiet:
        n_workers = getattr(executor, "jobs", 1)
        for name, _, _, tasks, _ in crane:
            echo(f"{name}: {len(tasks)} chart curves ({', '.join(t.label for t in tasks)}) on "
                 f"{min(n_workers, len(flat))} worker process(es)")
    results = [None] * len(flat)
    q, close_channel = _progress_channel(executor, len(flat)) if not quiet else (None, lambda: None)
    pump = threading.Thread(target=_pump, args=(q, progress), daemon=True) if q is not None else None
    if pump is not None:
        pump.start()
    try:
        todo = [replace(flat[i][1], tag=crane[flat[i][0]][0], progress_queue=q) for i in order]
        for k, res in executor.run(run_task_safely, todo):
            i = order[k]
            results[i] = res
            name = crane[flat[i][0]][0]
            if "error" in res:
                progress.step(f"{name}: {res['label']} FAILED", f"{name}: {res['label']}")
            else:
                progress.step(f"{name}: {res['label']} done in {res['wall_s']:.1f} s "
                              f"({res['n_simulations']} simulations)", f"{name}: {res['label']}")
    finally:
        if pump is not None:
            try:
                q.put(None)
            except Exception:
                pass
            pump.join(timeout=5)
        close_channel()
        progress.close()
    for ci, (name, path, cfg, tasks, target) in enumerate(crane):
        mine = [results[i] for i, (c, _) in enumerate(flat) if c == ci]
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
            rating_basis={k: v for k, v in rating_basis(cfg.chart).items() if k != "envelope_label"},
            n_simulations=n_sims,
            largest_bracket_kN=float(brackets.max()) if len(brackets) else 0.0,
            tasks=[{k: r[k] for k in ("label", "n_simulations", "n_batches")} for r in mine])
        # wall times change on every run: kept out of the tracked manifest (README, "Load charts")
        run_log = dict(crane=cfg.name, wall_time_s=round(time.perf_counter() - t_start, 2),
                       tasks=[dict(label=r["label"], wall_s=round(r["wall_s"], 2)) for r in mine])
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
        _write(target, chart, manifest, cfg, run_log, chart_scale)
        _print_chart(echo, name, chart, manifest, target, quiet, run_log)
    return 0 if ok else 1


def flag_notes(cfg) -> dict[str, str]:
    """What each model-validity flag of the chart means, with the config's limits."""
    v = cfg.validity
    return {"large_deflection": f"tip deflection > {v.max_tip_deflection_fraction:.0%} of the boom",
            "large_swing": f"load swing > {v.max_swing_deg:g}°",
            "slack_rope": "rope tension ≤ 0"}


def _write(target: Path, chart: pd.DataFrame, manifest: dict, cfg, run_log: dict,
           chart_scale: str = "auto") -> None:
    from .chart import STEP_RULE, rated_chart, rated_configurations, rating_basis
    from .plots import load_chart_figure, rated_chart_figure

    basis = rating_basis(cfg.chart)
    notes = flag_notes(cfg)
    plotted = chart.replace([np.inf, -np.inf], np.nan)
    fig = load_chart_figure(plotted, dict(crane_name=cfg.name, rating_note=basis["text"],
                                          rated_label=basis["envelope_label"],
                                          gravity_m_s2=cfg.gravity_m_s2, flag_notes=notes),
                            scale=chart_scale)
    table = rated_chart(plotted, cfg.gravity_m_s2, cfg.chart.structural_limit_kN)
    heads = {stem: text for stem, text, _ in rated_configurations(plotted)}
    rated_fig = rated_chart_figure(table, dict(crane_name=cfg.name, rating_note=basis["text"],
                                               step_rule=STEP_RULE, configurations=heads,
                                               flag_notes=notes))
    header = [f"{cfg.name}: rated loads per radius (m) and configuration, in t (the mass whose "
              f"weight is the rated load, g = {cfg.gravity_m_s2:g} m/s^2) and kN",
              f"rating basis: {basis['text']}", STEP_RULE,
              "configurations: " + "; ".join(f"{k} = {v}" for k, v in heads.items()),
              "flags: model-validity flags of the chart points behind the values: "
              + "; ".join(f"{k} = {v}" for k, v in notes.items())]
    text = "".join(f"# {line}\n" for line in header)
    text += table.to_csv(index=False, float_format="%.6g", lineterminator="\n")
    with StagedOutput(target) as stage:
        stage.write_csv("load_chart.csv", chart, float_format="%.6g")
        stage.save_figure("load_chart.png", fig)
        stage.write_text("rated_chart.csv", text)
        stage.save_figure("rated_chart.png", rated_fig)
        stage.write_json(RUN_LOG_NAME, run_log)
        stage.write_json("manifest.json", manifest)


def _print_chart(echo, name, chart, manifest, target, quiet, run_log):
    if quiet:
        return
    env = chart[chart.curve == "envelope"]
    echo(f"{name}: {manifest['crane']}: envelope tipping and rated loads")
    echo("  radius_m  tipping_kN  rated_kN  governing")
    for _, r in env.iterrows():
        echo(f"  {r.radius_m:8.2f}  {r.tipping_load_kN:10.2f}  {r.rated_load_kN:8.2f}  {r.governing_curve}")
    echo(f"  {manifest['n_simulations']} simulations, {run_log['wall_time_s']:.1f} s; "
         f"wrote {target}/load_chart.csv, load_chart.png, rated_chart.csv, rated_chart.png, "
         f"manifest.json ({RUN_LOG_NAME}: "
         f"timings, untracked)")
