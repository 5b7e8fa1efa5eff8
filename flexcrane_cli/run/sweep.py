"""``crane-chart sweep``: load charts for one or more cranes, in parallel, written atomically.

Each config gives one chart task per motion time and direction; all tasks of all configs go
to one executor. Every per-config failure (invalid YAML or values, an unsafe output name, a
crane that tips unloaded, a numerical failure, a chart with a non-finite or negative capacity,
an unreadable ``--check`` reference, a full disk) is reported by name; the others still
finish. Exit code 0 only if every chart was made (and, with --check, matches); 2 if no config
could be started; 1 otherwise.

Output (docs/robustness.md): the whole ``--out`` directory is locked against a second run
before any work; each chart directory ``--out/<name>/`` is replaced as a whole by one holding
this run's files only (:class:`~flexcrane_cli.io.commit.ChartDirectoryUpdate`; a foreign entry
in it is refused before any work). The manifest holds the SHA-256 of the config
bytes that were parsed (read once) and of every file of the set. ``--check DIR`` never writes
into DIR: without ``--out`` it only compares; an ``--out`` that is DIR is refused.
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import math
import os
import queue
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from .._version import __version__
from ..charts.chart import assemble_chart, compare_charts, rating_basis, with_overrides
from ..charts.coverage import coverage_text
from ..dynamics.motion import MOTION_KINDS
from ..charts.curves import plan_curves, run_curve_safely
from ..charts.plan import BuiltCrane
from ..config.messages import ConfigError
from ..config.reading import BUILTIN_NAME, check_output_name, load_config, read_config_bytes
from .executor import ProcessExecutor, WorkerDied, make_executor
from ..io.chart_files import RUN_LOG_NAME, chart_file_name, rated_chart_files, rated_chart_text
from ..io.chart_files import crane_description_sha256
from ..io.commit import ChartDirectoryUpdate, OutputError, OutputLock, check_chart_folder
from ..dynamics.simulate import SimulationError

DEFAULT_OUT = Path("charts")
CAPACITY_CURVES = ("static", "dynamic", "envelope", "slewing", "slewing_static")
REFERENCE_COLUMNS = ("curve", "direction", "motion_time_s", "radius_m", "tipping_load_kN",
                     "rated_load_kN")


class _Progress:
    """Sweep progress from the first second: a line (or a rich bar row) per chart curve when it
    starts, after every batched integration inside it and when it is done.

    Events come from the workers through a queue (:func:`~flexcrane_cli.charts.chart.run_task`); :meth:`event` and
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


def _same_or_inside(a: Path, b: Path) -> bool:
    """Whether directory a is b or lies inside it (after resolving links)."""
    ra, rb = os.path.realpath(a), os.path.realpath(b)
    return ra == rb or ra.startswith(rb.rstrip(os.sep) + os.sep)


def resolve_out(out, check) -> Path | None:
    """The output directory: ``--out``, else ``charts`` -- or None (compare only) with --check.
    A check never writes into its reference."""
    if out is None:
        return None if check is not None else DEFAULT_OUT
    out = Path(out)
    if check is not None and _same_or_inside(out, Path(check)):
        raise ConfigError([_NOT_INTO_REFERENCE.format(out=str(out), check=str(check))])
    return out


_NOT_INTO_REFERENCE = ("--out: {out!r}: is (or is inside) the --check reference {check!r}; a check "
                       "never writes into its reference: give another --out, or leave --out out "
                       "to compare only")


def run_sweep(paths, times=None, directions=None, radii=None, tolerance_kN=None, jobs=None,
              rigid=False, out=None, check=None, quiet=False, echo=print, err=print,
              chart_scale="auto", motion=None, lmi=False, safe_luffing=False, loads_kN=None,
              report=False, slew=None, scheduler=None, slew_motion=False, wind=None,
              outriggers=False) -> int:
    out_dir = resolve_out(out, check)
    lock = OutputLock(out_dir) if out_dir is not None else contextlib.nullcontext()
    extras = dict(motion=motion, lmi=lmi, safe_luffing=safe_luffing, loads_kN=loads_kN,
                  report=report,  # docs/operator_motions.md, lmi.md, safe_luffing.md, report.md
                  slew_motion=slew_motion,  # docs/slewing_motion.md
                  wind=wind,  # docs/load_cases.md
                  outriggers=outriggers, slew=slew)  # docs/lift_planning.md
    with lock:
        try:
            return _run_locked(paths, times, directions, radii, tolerance_kN, jobs, rigid, out_dir,
                               check, quiet, echo, err, chart_scale, extras, slew, scheduler)
        except _SweepStopped:
            return 1


def _prepare(inp, name, times, directions, radii, tolerance_kN, rigid, slew=None, motion=None,
             slew_motion=False):
    """Read (once), validate, build (once) and preflight one config (or family member,
    :mod:`~flexcrane_cli.config.family`), and plan its curves: (crane, tasks, source: the bytes
    read once and the description before overrides, :class:`~flexcrane_cli.io.report.ConfigSource`)."""
    from ..charts.preflight import preflight
    from ..io.report import ConfigSource

    path = inp.path
    for part in name.split("/"):  # a family member: <family>/<member>
        check_output_name(part, path)
    data = read_config_bytes(path)
    described = load_config(path, data) if inp.family is None else inp.load()
    source = ConfigSource(str(path) if path is not None else f"<built-in {BUILTIN_NAME}>", data,
                          described)
    cfg = with_overrides(described, times, directions, radii, tolerance_kN)
    crane = BuiltCrane.build(cfg, rigid)
    try:
        preflight(cfg, crane.run_model, motion)
    except ConfigError as exc:
        given = {"motion.times_s": ("--times", times), "chart.tolerance_kN": ("--tolerance-kN",
                                                                              tolerance_kN)}
        lines = []
        for p in exc.problems:
            opt = next((o for k, (o, v) in given.items() if v is not None and p.startswith(k)), None)
            lines.append(f"{opt} (overrides {p})" if opt else p)
        raise ConfigError(lines) from None
    return crane, plan_curves(crane, motion, slew, slew_motion), source


def _run_locked(paths, times, directions, radii, tolerance_kN, jobs, rigid, out_dir, check,
                quiet, echo, err, chart_scale="auto", extras=None, slew=None, scheduler=None) -> int:
    extras = extras or dict(motion=None)
    from ..charts import sectors as sector_chart
    from ..charts import slew_chart
    from ..config import family

    t_start = time.perf_counter()
    ok = True
    crane = []  # (name, path, cfg, tasks, sha256)
    names = set()
    inputs = family.sweep_inputs(paths)  # a family file: one input per member
    if extras.get("wind"):  # --wind: every crane once per wind speed (docs/load_cases.md)
        inputs = family.wind_inputs(inputs, extras["wind"])
    for inp in inputs:
        name, path = inp.name, inp.path
        try:
            if name in names:
                raise ConfigError([f"two configs share the name '{name}' (output folder)"], str(path))
            names.add(name)
            if inp.error is not None:  # a family file that cannot be expanded
                raise inp.error
            built, tasks, source = _prepare(inp, name, times, directions, radii, tolerance_kN, rigid, slew,
                                       extras["motion"], extras.get("slew_motion", False))
            if extras.get("outriggers"):  # docs/lift_planning.md: refused before any work
                from ..charts.outrigger_table import outrigger_problems

                if outrigger_problems(built.cfg):
                    raise ConfigError(outrigger_problems(built.cfg))
            if out_dir is not None and check is not None and (
                    _same_or_inside(out_dir / name, Path(check) / name)
                    or _same_or_inside(Path(check) / name, out_dir / name)):
                raise ConfigError([_NOT_INTO_REFERENCE.format(out=str(out_dir), check=str(check))])
            if out_dir is not None:  # replaceable as a whole: nothing foreign in it (before any work)
                check_chart_folder(out_dir / name, "--out", within=out_dir)
        except (ConfigError, OutputError) as exc:
            _report(err, name, exc)
            ok = False
            continue
        except Exception as exc:  # a bug for this config only: report it, go on
            err(f"{name}: internal error: {type(exc).__name__}: {exc}")
            ok = False
            continue
        crane.append((name, path, built, tasks, source))
    if not crane:
        return 2
    flat = [(ci, t) for ci, c in enumerate(crane) for t in c[3]]
    order = _longest_first(flat, [_last_task_seconds(out_dir, c[0]) for c in crane])
    executor = make_executor(jobs, scheduler)
    progress = _Progress(len(flat), quiet, echo)
    if not quiet:
        n_workers = getattr(executor, "jobs", 1)
        for name, _, _, tasks, _ in crane:
            echo(f"{name}: {len(tasks)} chart curves ({', '.join(t.label for t in tasks)}) on "
                 f"{min(n_workers, len(flat))} worker process(es)")
    if scheduler is None:  # compile once here: forked workers inherit it (docs/install.md)
        _warm_up(crane[0][2], None if quiet else echo)
    results = [None] * len(flat)
    # per-batch progress events need a queue the workers reach; not on a Dask cluster
    q, close_channel = (_progress_channel(executor, len(flat)) if not (quiet or scheduler)
                        else (None, lambda: None))
    pump = threading.Thread(target=_pump, args=(q, progress), daemon=True) if q is not None else None
    if pump is not None:
        pump.start()
    try:
        todo = [replace(flat[i][1], tag=crane[flat[i][0]][0], progress_queue=q) for i in order]
        with contextlib.closing(executor.run(run_curve_safely, todo, _import_output_modules
                                             if out_dir is not None else None)) as it:
            for k, res in _worker_deaths_named(it, todo, err):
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
    charts, stamps, parts = {}, {}, []
    for ci, (name, path, built, tasks, source) in enumerate(crane):
        mine = [results[i] for i, (c, _) in enumerate(flat) if c == ci]
        mine, sectors = sector_chart.split(mine)
        mine, slews = slew_chart.split(mine)
        parts.append(dict(mine=mine, curves=[t for t in tasks if not (t.is_sector or t.is_slew)],
                          sectors=([t for t in tasks if t.is_sector], sectors),
                          slews=([t for t in tasks if t.is_slew], slews)))
    assembled, pngs = {}, {}
    if out_dir is not None and scheduler is None and jobs != 1:  # the figures, in parallel
        assembled, pngs = _render_chart_figures(crane, parts, extras["motion"], chart_scale, jobs)
    for ci, (name, path, built, _, source) in enumerate(crane):
        mine = parts[ci]["mine"]
        failed = [r for r in mine if "error" in r]
        if failed:
            for r in failed:
                err(f"{name}: {r['label']}: {r['error']}")
            ok = False
            continue
        try:
            done, chart = _finish(name, path, built, parts[ci]["curves"], source, mine, out_dir,
                                  check, quiet, echo, err, t_start, chart_scale,
                                  parts[ci]["sectors"], extras, jobs, parts[ci]["slews"],
                                  assembled.get(name), pngs.get(name))
            ok &= done
            charts[name] = (chart, built.cfg)
            stamps[name] = _stamp(path, built, source)
        except (ConfigError, OutputError, SimulationError) as exc:
            _report(err, name, exc)
            ok = False
        except BrokenPipeError:  # stdout closed (`| head`): not this config's failure
            raise
        except Exception as exc:  # a bug for this config only: report it, go on
            err(f"{name}: internal error: {type(exc).__name__}: {exc}")
            ok = False
    if out_dir is not None:
        from ..io.family_summary import write_family_summaries

        ok = write_family_summaries(out_dir, inputs, charts, err, stamps) and ok
    return 0 if ok else 1


def _import_output_modules() -> None:
    """While the workers compute the curves: import what writing the charts needs afterwards
    (matplotlib and the figure modules, ≈ 0.4 s), so that it is not serial time after the last
    curve (docs/speed.md, round 3). A failure here is reported where the module is used."""
    try:
        from ..io import chart_figures  # noqa: F401
    except Exception:
        pass


def _last_task_seconds(out_dir: Path | None, name: str) -> dict[str, float]:
    """label → wall seconds of each curve in the last run's ``run_log.json`` of this chart
    folder ({} if there is none, or it is unreadable: only the order of the work uses it)."""
    import json
    import stat

    if out_dir is None:
        return {}
    try:  # non-blocking and a regular file only: a FIFO in its place never hangs the sweep
        fd = os.open(out_dir / name / RUN_LOG_NAME, os.O_RDONLY | os.O_NONBLOCK)
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                return {}
            log = json.loads(os.read(fd, 1 << 20))
        finally:
            os.close(fd)
        return {str(t["label"]): float(t["wall_s"]) for t in log["tasks"]
                if math.isfinite(float(t["wall_s"]))}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


def _longest_first(flat, last_seconds) -> list[int]:
    """The order the curves go to the workers: longest first (the pool then ends with short
    ones: less idle time). The last run's times of the same curves when every curve has one
    (docs/speed.md, round 3), else the motion time. Results do not depend on the order."""
    if flat and all(t.label in last_seconds[ci] for ci, t in flat):
        return sorted(range(len(flat)), key=lambda k: -last_seconds[flat[k][0]][flat[k][1].label])
    return sorted(range(len(flat)), key=lambda k: -flat[k][1].motion_time_s)


class _SweepStopped(Exception):
    """The sweep cannot go on (a worker died); the message is already out."""


def _worker_deaths_named(results, todo, err):
    """The executor's results; a dead worker ends the sweep with one line naming its curve."""
    try:
        yield from results
    except WorkerDied as exc:
        task = todo[exc.index]
        err(f"{task.tag}: {task.label}: {exc}")
        raise _SweepStopped() from None


def _assemble(crane: BuiltCrane, mine, slews):
    """(the chart, the slewing chart's table) of one config from its curves' rows; the rows
    of the slewing-motion chart join the envelope (docs/slewing_motion.md)."""
    from ..charts import slew_chart

    slew_df, slew_rows = slew_chart.chart_parts(crane, *slews)
    chart = assemble_chart(crane, [row for r in mine for row in r["rows"]] + slew_rows)
    verify_capacities(chart)
    return chart, slew_df


def _render_chart_figures(crane, parts, motion, chart_scale, jobs) -> tuple[dict, dict]:
    """The :data:`~flexcrane_cli.io.chart_figures.CHART_FIGURES` of every config, rendered in
    worker processes (two figures at a time on two cores, and the configs of a family side by
    side, instead of one after the other in this process; docs/speed.md): ({name: (chart,
    slew table)}, {name: {stem: PNG bytes}}). A config whose chart cannot be assembled, and
    all of them if the pool fails, are left out: :func:`_finish` then does the work itself and
    reports what goes wrong, as without this step (a failed pool keeps the assembled charts)."""
    from ..io.chart_figures import CHART_FIGURES, chart_figure_png  # matplotlib: when drawing

    assembled, work = {}, []
    for (name, path, built, _, source), part in zip(crane, parts):
        if any("error" in r for r in part["mine"]):
            continue
        try:
            assembled[name] = _assemble(built, part["mine"], part["slews"])
        except Exception:  # reported by _finish, which assembles it again
            continue
        stamp = _stamp(path, built, source)
        work += [(name, (stem, built.cfg, assembled[name][0], motion, chart_scale, stamp))
                 for stem in CHART_FIGURES]
    pngs: dict = {}
    try:
        for k, png in ProcessExecutor(jobs).run(chart_figure_png, [job for _, job in work]):
            pngs.setdefault(work[k][0], {})[work[k][1][0]] = png
    except Exception:  # e.g. a worker that died: every figure is drawn here instead
        return assembled, {}
    return assembled, pngs


def _stamp(path, built: BuiltCrane, source) -> dict:
    """The provenance stamp on every figure of one config
    (:func:`~flexcrane_cli.io.layout.provenance`)."""
    from ..io.layout import provenance

    return provenance(path, hashlib.sha256(source.data).hexdigest(), built.run_model.rigid,
                      built.cfg.boom.theory)


def _warm_up(built: BuiltCrane, echo) -> None:
    """Compile (or load) the solver in this process before any worker starts, saying so when
    it really compiles; the models are the crane's and its rigid twin (the first guess)."""
    from ..dynamics.warm_up import ensure_compiled

    model = built.run_model
    ensure_compiled([model] if model.rigid else [model, model.as_rigid()], built.cfg, echo)


def _report(err, name, exc) -> None:
    for line in str(exc).splitlines():
        err(f"{name}: {line}")


def _finish(name, path, crane, tasks, source, mine, out_dir, check, quiet, echo, err,
            t_start, chart_scale="auto", sectors=((), ()), extras=None,
            jobs=None, slews=((), ()), assembled=None, pngs=None) -> tuple[bool, pd.DataFrame]:
    """Assemble, verify, compare and write one config's chart; (False if it failed or differs,
    the chart). ``crane``: the :class:`~charts.plan.BuiltCrane` the tasks were planned for;
    ``source``: the description as read once (hashed into the manifest, embedded in a report);
    ``sectors``: (sector tasks, their results) for the slewing-sector chart; ``slews``: (slew
    tasks, their results) for the slewing-motion chart, whose rows join the envelope;
    ``assembled``, ``pngs``: the chart and its figures as :func:`_render_chart_figures` made
    them (else made here)."""
    from ..charts import slew_chart
    from ..io.sector_figures import writer
    from ..io.slew_figures import slew_chart_figure

    cfg, rigid = crane.cfg, crane.rigid
    sha = hashlib.sha256(source.data).hexdigest()
    stamp = _stamp(path, crane, source)
    extras = extras or dict(motion=None)
    motion = extras["motion"]
    chart, slew_df = assembled if assembled is not None else _assemble(crane, mine, slews)
    n_sims = sum(r["n_simulations"] for r in mine)
    brackets = chart.loc[chart.curve == "dynamic", "bracket_kN"].astype(float)
    from ..charts.coverage import definition_labels, left_out_text

    coverage = coverage_text(chart, definition_labels(cfg))
    manifest = dict(
        config=str(path) if path is not None else f"<built-in {BUILTIN_NAME}>",
        config_sha256=sha, crane_sha256=crane_description_sha256(source.cfg), crane=cfg.name,
        package_version=__version__,
        settings=dict(motion_times_s=sorted({t.motion_time_s for t in tasks}, reverse=True),
                      directions=sorted({t.direction for t in tasks}, reverse=True),
                      radii_m=list(tasks[0].radii_m), tolerance_kN=tasks[0].tolerance_kN,
                      rigid=rigid, motion_definition=motion or "covered_motions",
                      motion_definitions=sorted({t.motion for t in tasks},
                                                key=MOTION_KINDS.index),
                      envelope_covers=coverage,
                      not_covered=left_out_text(cfg) if motion is None else "",
                      safety_factor=cfg.chart.safety_factor,
                      stability_percent=cfg.chart.stability_percent,
                      structural_limit_kN=cfg.chart.structural_limit_kN,
                      solver=cfg.solver.model_dump()),
        rating_basis={k: v for k, v in rating_basis(cfg.chart, coverage, load_cases=cfg).items()
                      if k != "envelope_label"},
        **_load_case_entry(cfg),
        n_simulations=n_sims,
        largest_bracket_kN=float(brackets.max()) if len(brackets) else 0.0,
        self_check=_self_check_summary(mine),
        tasks=[{k: r[k] for k in ("label", "n_simulations", "n_batches")} for r in mine])
    if "/" in name:  # a family member <family>/<member>: the report expands it from the family
        manifest["family"] = dict(zip(("name", "member"), name.split("/", 1)))
    # wall times change on every run: kept out of the tracked manifest (docs/reading_charts.md)
    run_log = dict(crane=cfg.name, created_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                   wall_time_s=round(time.perf_counter() - t_start, 2),
                   tasks=[dict(label=r["label"], wall_s=round(r["wall_s"], 2),
                               self_check_s=round(r.get("self_check", {}).get("wall_s", 0.0), 2))
                          for r in mine])
    ok = True
    if check is not None:
        ok = _check_against(name, chart, Path(check) / name / chart_file_name(motion, "csv"),
                            2 * tasks[0].tolerance_kN, echo, err,
                            cfg.chart.check_relative_tolerance)
    if out_dir is not None:
        target = out_dir / name
        tables = {}
        if extras.get("lmi") or extras.get("safe_luffing") or extras.get("outriggers"):
            from .extras import ExtrasError, compute_extras  # before anything is written

            try:
                tables = compute_extras(crane, chart, motion, extras["lmi"],
                                        extras["safe_luffing"], extras["loads_kN"], jobs,
                                        extras.get("outriggers", False), extras.get("slew"))
            except ExtrasError as exc:
                raise SimulationError(str(exc)) from None
            if "outrigger_loads" in tables:
                from ..charts.outrigger_table import manifest_entry

                manifest["outrigger_loads"] = manifest_entry(crane.cfg, tables["outrigger_loads"][0])
        slew_write = slew_chart.writer(crane, *slews, slew_df, manifest,
                                       functools.partial(slew_chart_figure, meta=stamp))
        report = source if extras.get("report") else None
        _write(target, chart, manifest, cfg, run_log, chart_scale, motion, tables,
               writer(crane, *sectors, manifest, stamp), slew_write, stamp, report, pngs)
        files = [chart_file_name(motion, "csv"), chart_file_name(motion, "png"),
                 chart_file_name(motion, "csv", "rated_chart"),
                 chart_file_name(motion, "png", "rated_chart"),
                 chart_file_name(motion, "png", "range_diagram"),
                 chart_file_name(motion, "json", "manifest")]
        files += [f"{k}.{ext}" for k in tables for ext in ("csv", "png")]
        files += ["slew_chart.csv", "slew_chart.png"] if slew_write is not None else []
        files += ["report.html"] if report else []
        _print_chart(echo, name, chart, manifest, f"wrote {target}/{', '.join(files)} "
                     f"({RUN_LOG_NAME}: timings, untracked)", quiet, run_log)
    else:
        _print_chart(echo, name, chart, manifest, "compared only (no --out: nothing written)", quiet,
                     run_log)
    return ok, chart


def _load_case_entry(cfg) -> dict:
    """The manifest's ``load_cases`` (docs/load_cases.md §5), for configs with a wind, ground or
    hoist section (a manifest of a config without them stays as it was)."""
    if all(getattr(cfg, k, None) is None for k in ("wind", "ground", "hoist")):
        return {}
    from ..charts.load_case_basis import load_case_values

    return {"load_cases": load_case_values(cfg)}


def _self_check_summary(results) -> dict:
    """What the curves' self-checks re-ran (docs/numerics.md): simulations at halved solver
    tolerances (included in n_simulations) and the largest move of a checked tipping load."""
    checks = [r["self_check"] for r in results if r.get("self_check")]
    return dict(n_simulations=sum(c["n_simulations"] for c in checks),
                largest_shift_kN=round(max((c["largest_shift_kN"] for c in checks), default=0.0), 6))


def verify_capacities(chart: pd.DataFrame) -> None:
    """A chart never holds a negative or non-finite capacity: SimulationError naming the point."""
    cap = chart[chart.curve.isin(CAPACITY_CURVES)]
    for col in ("tipping_load_kN", "rated_load_kN"):
        vals = pd.to_numeric(cap[col], errors="coerce").to_numpy(float)
        bad = ~(np.isfinite(vals) & (vals >= 0))
        if bad.any():
            r = cap[bad].iloc[0]
            what = r.curve if r.curve != "dynamic" else f"dynamic {r.motion_time_s:g} s {r.direction}"
            raise SimulationError(
                f"{what} curve at R = {r.radius_m:g} m: {col} = {vals[bad][0]:g} is not a capacity "
                f"({int(bad.sum())} such points); no chart was written: a dynamic curve without a "
                f"tipping load below the search cap (20 x the rigid chart) means the crane data or "
                f"solver settings are off, check them (or run with --rigid to compare)")


def read_reference(path: Path) -> pd.DataFrame:
    """A stored load chart for --check; OutputError (one line) if it is not one."""
    from io import BytesIO

    from ..io.atomic import UnsafeFileError, read_regular_file
    from ..io.verify import MAX_CHART_FILE_BYTES

    try:  # a regular file of bounded size: a FIFO or a link to anywhere never hangs or leaks
        df = pd.read_csv(BytesIO(read_regular_file(path, MAX_CHART_FILE_BYTES)),
                         keep_default_na=False, na_values=[""])
    except FileNotFoundError:
        raise OutputError(f"--check: no stored chart at {path}", exit_code=1) from None
    except UnsafeFileError as exc:
        raise OutputError(f"--check: {path}: is {exc.why}; a stored chart is a regular file",
                          exit_code=1) from None
    except (OSError, UnicodeDecodeError, ValueError, pd.errors.ParserError,
            pd.errors.EmptyDataError) as exc:
        reason = " ".join(str(exc).split())[:100] or type(exc).__name__
        raise OutputError(f"--check: {path}: not a load chart CSV ({reason})", exit_code=1) from None
    missing = [c for c in REFERENCE_COLUMNS if c not in df.columns]
    if missing:
        raise OutputError(f"--check: {path}: not a load chart: no column(s) {', '.join(missing)}",
                          exit_code=1)
    for c in ("motion_time_s", "radius_m", "tipping_load_kN", "rated_load_kN"):
        df[c] = pd.to_numeric(df[c], errors="coerce")
    return df


def _check_against(name, chart, stored_path, tolerance_kN, echo, err, rel_tol=0.005) -> bool:
    stored = read_reference(stored_path)
    problems = compare_charts(chart, stored, tolerance_kN, rel_tol)
    for p in problems[:20]:
        err(f"{name}: --check: {p}")
    if problems:
        err(f"{name}: --check: {len(problems)} differences beyond tolerance")
        return False
    echo(f"{name}: matches {stored_path}")
    return True


def _write(target: Path, chart: pd.DataFrame, manifest: dict, cfg, run_log: dict,
           chart_scale: str = "auto", motion: str | None = None, tables: dict | None = None,
           extra=None, slew_extra=None, stamp: dict | None = None, report=None,
           pngs: dict | None = None) -> None:
    """Publish one chart folder as a whole; with ``report`` (the config source) the report is
    built from the staged, complete set and published with it (docs/report.md). ``pngs``:
    the chart's figures already rendered ({stem: PNG bytes}), else drawn here."""
    from ..io.chart_figures import CHART_FIGURES, chart_figure

    if pngs is not None:
        rated_text, figs = rated_chart_text(cfg, chart, motion, stamp), None
    else:  # drawn here: the rated text and figure from one rated table
        rated_text, rated_fig = rated_chart_files(cfg, chart, motion, stamp)
        figs = {stem: rated_fig if stem == "rated_chart" else
                chart_figure(stem, cfg, chart, motion, chart_scale, stamp) for stem in CHART_FIGURES}

    def stage_figure(stage, stem):
        name = chart_file_name(motion, "png", stem)
        if figs is None:
            stage.write_bytes(name, pngs[stem])
        else:
            stage.save_figure(name, figs[stem])

    with ChartDirectoryUpdate(target) as stage:
        stage.write_csv(chart_file_name(motion, "csv"), chart, float_format="%.6g")
        stage_figure(stage, "load_chart")
        stage.write_text(chart_file_name(motion, "csv", "rated_chart"), rated_text)
        stage_figure(stage, "rated_chart")
        stage_figure(stage, "range_diagram")
        if tables:
            from .extras import stage_extras

            stage_extras(stage, tables, stamp)
        if extra is not None:  # e.g. the slewing-sector chart, published with the others
            extra(stage)
        if slew_extra is not None:  # the slewing-motion chart (docs/slewing_motion.md)
            slew_extra(stage)
        stage.write_json(chart_file_name(motion, "json", "manifest"),
                         manifest | {"files_sha256": stage.staged_sha256()})
        # after the manifest: its timings are not among the hashed, tracked files
        stage.write_json(RUN_LOG_NAME, run_log)
        if report is not None:  # from the staged files and the bytes read once: it verifies
            from ..io.report import REPORT_NAME, build_report

            stage.write_text(REPORT_NAME, build_report(stage.staging_dir, source=report))


def _print_chart(echo, name, chart, manifest, wrote, quiet, run_log):
    if quiet:
        return
    env = chart[chart.curve == "envelope"]
    echo(f"{name}: {manifest['crane']}: envelope tipping and rated loads (envelope = lowest of "
         f"{manifest['settings']['envelope_covers']})")
    echo("  radius_m  tipping_kN  rated_kN  governing")
    for _, r in env.iterrows():
        echo(f"  {r.radius_m:8.2f}  {r.tipping_load_kN:10.2f}  {r.rated_load_kN:8.2f}  {r.governing_curve}")
    echo(f"  {manifest['n_simulations']} simulations, {run_log['wall_time_s']:.1f} s; {wrote}")
