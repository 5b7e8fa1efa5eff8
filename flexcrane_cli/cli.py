"""``crane-chart``: the command-line front end (typer). Orchestration only: physics lives in
:mod:`~flexcrane_cli.dynamics.simulate`, :mod:`~flexcrane_cli.charts.tipping`, :mod:`~flexcrane_cli.dynamics.modal`; files are written by :mod:`~flexcrane_cli.io.commit`."""
from __future__ import annotations

import functools
import json
import math
import os
import re
import signal
import sys
import threading
from pathlib import Path
from typing import List, Optional

import typer

from ._version import __version__

# Only typer at import time: `--help`, `--version` and every `COMMAND --help` must start fast
# (docs/speed.md, Start-up); each command imports the config and physics modules it needs.

# plain (click) help: laid out like a manual page, flags shown as flags
app = typer.Typer(add_completion=False, no_args_is_help=True, rich_markup_mode=None,
                  help="""Tipping-load charts of mobile cranes with flexible booms.

A crane is described in YAML (configs/coles930.yaml; the same COLES 930 is built in and used
when no CONFIG is given). Units: m, kg, N, kN for loads, s, degrees. Run 'crane-chart COMMAND
--help' for what a command writes, its defaults and an example.

\b
Exit codes (every command):
  0    done
  1    a numerical failure or a --check difference (the message says what to try)
  2    bad input: one line per problem, naming the option or config key (no traceback)
  130  interrupted (Ctrl-C); no partial output is written

\b
Example:
  crane-chart validate configs/coles930.yaml
  crane-chart sweep configs/coles930.yaml        # writes charts/coles930/
""")

_STATE = {"debug": False}
EXIT_BAD_INPUT = 2
EXIT_FAILED = 1
#: Resource bound of `modes`: boom angles of the loaded table (one eigenproblem each).
MAX_MODE_ANGLES = 10_000


def _err(msg: str) -> None:
    typer.echo(f"error: {msg}", err=True)


def _sigterm_as_interrupt(signum, frame):
    raise KeyboardInterrupt


def guarded(fn):
    """Turn the known failure classes into one-line messages and exit codes (no traceback).
    SIGTERM is handled like Ctrl-C (staged output discarded, workers stopped)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
        try:
            return fn(*args, **kwargs)
        except typer.Exit:
            raise
        except BrokenPipeError:  # `crane-chart simulate | head`: the files are written already
            try:
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
            except (OSError, ValueError):
                pass
            _err("output pipe closed (broken pipe); the files were written as reported so far")
            raise typer.Exit(EXIT_FAILED)
        except KeyboardInterrupt:
            _err("interrupted; no partial output was written")
            raise typer.Exit(130)
        except Exception as exc:
            if _STATE["debug"]:
                raise
            raise typer.Exit(_report_failure(exc))

    return wrapper


def _report_failure(exc: Exception) -> int:
    """The message of a failed command on stderr (one line per problem); its exit code. The
    error classes are imported here, once a command failed, not at start-up."""
    from .config.messages import ConfigError
    from .io.commit import OutputError
    from .dynamics.simulate import SimulationError

    if isinstance(exc, ConfigError):
        for line in str(exc).splitlines():
            _err(line)
        return EXIT_BAD_INPUT
    if isinstance(exc, OutputError):
        _err(str(exc))
        return getattr(exc, "exit_code", EXIT_BAD_INPUT)
    if isinstance(exc, SimulationError):
        _err(str(exc))
        return EXIT_FAILED
    # a bug: still one line, the traceback on --debug
    _err(f"internal error: {type(exc).__name__}: {exc} (run with --debug for the traceback)")
    return EXIT_FAILED


def _print_version(value: bool):
    if value:
        typer.echo(__version__)
        raise typer.Exit()


@app.callback()
def main(debug: bool = typer.Option(False, "--debug", help="Show tracebacks on errors."),
         version: bool = typer.Option(False, "--version", help="Print the version and exit.",
                                      is_eager=True, callback=_print_version)):
    _STATE["debug"] = debug


def _bad(key: str, value, allowed: str):
    from .config.messages import ConfigError

    raise ConfigError([f"{key}: {value!r}: {allowed}"])


def _plausible(key: str, value: float, config_key: str) -> None:
    """An option overriding a config value obeys the same plausibility bounds."""
    from .config.values import PLAUSIBLE

    lo, hi = PLAUSIBLE[config_key]
    if not lo <= value <= hi:
        _bad(key, value, f"outside the plausible range {lo:g} .. {hi:g} (as "
                         f"{config_key.replace('[]', '')}; docs/robustness.md, plausibility bounds)")


@app.command()
@guarded
def simulate(
    config: Optional[Path] = typer.Argument(None, help="Crane YAML (default: built-in COLES 930)."),
    time: float = typer.Option(10.0, "--time", "-T", help="Motion time T in s (> 0)."),
    load: float = typer.Option(None, "--load", help="Hook load in kN (> 0; default: the config's motion.hook_load_kN)."),
    direction: str = typer.Option("up", "--direction", help="Luffing direction: up or down."),
    rigid: bool = typer.Option(False, "--rigid", help="Rigid boom (no modal coordinates); default: the config's boom.rigid."),
    ramp: Optional[float] = typer.Option(None, "--ramp", help="Length of each speed ramp in s (default: the config's ramp rule)."),
    profile: Optional[str] = typer.Option(None, "--profile", help="Speed profile: cycloidal or trapezoidal (default: motion.profile)."),
    out: Optional[Path] = typer.Option(
        None, "--out", help="Output directory (default: out/<config name>-<direction>-<T>s, "
                            "with -rigid for a rigid boom: one folder per run)."),
    no_plots: bool = typer.Option(False, "--no-plots", help="Write history.csv only (no PNG figures)."),
    motion: str = typer.Option("full", "--motion", help="full, from_radius, to_radius, lmi_stop (docs/operator_motions.md), slew (docs/slewing_motion.md) or lift_off (docs/load_cases.md)."),
    radius: Optional[float] = typer.Option(None, "--radius", help="Chart radius in m where an operator motion starts or stops, where the boom stands while slewing, or where the load is lifted off."),
    slew_from: Optional[float] = typer.Option(None, "--slew-from", help="--motion slew: first slew angle in deg (0: over the front; default slewing.from_to_deg)."),
    slew_to: Optional[float] = typer.Option(None, "--slew-to", help="--motion slew: last slew angle in deg (positive towards the left; default slewing.from_to_deg)."),
    slew_angle: float = typer.Option(0.0, "--slew-angle", help="Luffing: the slew angle in deg of the boom plane, for the four pad forces of history.csv (needs a footprint; docs/lift_planning.md)."),
):
    """Simulate one luffing motion of the crane with a hook load, one slew (--motion slew), or
    lifting the load off the ground (--motion lift_off).

    The boom luffs over the config's motion.working_range_deg (up: from the first angle to the
    second) in --time seconds with the prescribed piston speed (cycloidal or trapezoidal
    ramps); the crane tips where the rear jack force F_A <= 0.

    \b
    Writes into the output directory (all files or none):
      history.csv         time history, SI units in the column names: t_s, theta_deg,
                          radius_m, piston_force_N, F_A_N, F_B_N (front jack: tips
                          backwards when <= 0), defl_node<j>_s<s>m_m (transverse
                          deflection of node j at s m from A0), quasi_static_defl_...,
                          swing_deg, rope_tension_N, eta<k>, flag_<validity limit>,
                          pad_<jack>_N (with a footprint: the four pad forces at
                          --slew-angle; pad_<jack>_kPa with pads.bearing_size_m)
      piston_force.png    piston force [kN] vs boom angle
      deflections.png     deflections [mm] at the config's plots.stations
      tip_response.png    tip deflection, its spectrum and spectrogram (dynamic part) with the
                          loaded-crane frequencies of 'modes'
      tipping.png         F_A [kN] vs boom angle with the tipping region
    (--no-plots: history.csv only; the figures of an earlier run in the folder are removed.)
    A summary (peak piston force, minimum F_A, tipping angle,
    plotted boom points) is printed.

    \b
    --motion lift_off --radius R (docs/load_cases.md): the boom at rest at R, the hook rising at
    hoist.hook_speed_m_s from a slack rope until the load leaves the ground. Writes
      history.csv         t_s, rope_force_N, load_height_m, on_ground, F_A_N, ... of the run
      lift_off_chart.csv  per chart radius the smallest load that tips the crane while lifted
                          off, beside the static tipping loads; phi there; rated load
      phi_table.csv       phi = max rope force / W over radius and load, the closed forms
                          (rigid boom; rope and tip in series) and EN 13001-2's phi2, HC1-HC4
      lift_off.png, lift_off_chart.png

    \b
    Defaults: CONFIG = the built-in COLES 930; --load = motion.hook_load_kN; --ramp from
    motion.ramp_s_by_time (else motion.ramp_fraction_of_time x T); --profile = motion.profile.
    Exit codes: 0 done, 1 numerical failure, 2 bad option or config, 130 interrupted.

    --motion slew (docs/slewing_motion.md): the boom stands at --radius, the superstructure
    turns from --slew-from to --slew-to in --time seconds (ramps of slewing.ramp_s or --ramp),
    then rests for operator_motions.dwell_s, the load swinging in 3-D; history.csv holds t_s,
    psi_deg, swing_radial_deg, swing_tangential_deg, the load's position, rope_tension_N,
    margin_<edge>_Nm (front, left, rear, right: the stabilising moment about each footprint
    edge, positive = stands) and reaction_<edge>_N; the figure is slew.png.

    \b
    Example:
      crane-chart simulate configs/coles930.yaml --time 10 --load 32.4 --direction up
      crane-chart simulate configs/coles930.yaml --motion slew --radius 11.96 --slew-from 0 \\
          --slew-to 90 --time 10 --load 30
    """
    _one_blas_thread()
    from .cli_simulate import (SIMULATE_OPTIONS, default_simulate_dir, print_summary,
                               simulate_lift_off, simulate_slew)

    from .dynamics.motion import MOTION_KINDS

    simulate_motions = MOTION_KINDS + ("slew", "lift_off")
    if motion not in simulate_motions:
        _bad("--motion", motion, "allowed: " + ", ".join(simulate_motions))
    if motion == "slew":
        return simulate_slew(config, time, load, rigid, ramp, out, no_plots, radius, slew_from,
                              slew_to, profile)
    for opt, value in (("--slew-from", slew_from), ("--slew-to", slew_to)):
        if value is not None:
            _bad(opt, value, "only with --motion slew")
    from .api import Simulation, load_crane, run_settings
    from .dynamics.simulate import simulate as run
    from .dynamics.warm_up import ensure_compiled
    from .geometry.stations import boom_points
    from .io.commit import OutputLock, StagedOutput, ensure_writable_dir

    from .api import check_slew_angle

    check_slew_angle(slew_angle, "--slew-angle")
    crane = load_crane(config, rigid=rigid)
    cfg, model = crane.cfg, crane.model
    if motion == "lift_off":
        return simulate_lift_off(crane, config, radius, load, out, no_plots)
    settings = run_settings(crane, time, load, direction, ramp, profile, motion, radius,
                            names=SIMULATE_OPTIONS)
    if out is None:
        out = default_simulate_dir(config, settings.direction, time, model.rigid)
    ensure_writable_dir(out)
    points = boom_points(cfg.plots.stations, cfg.station_names_m(), model.boom.fe.s_nodes)
    with OutputLock(out):  # one writer per --out, taken before any work
        ensure_compiled([model], cfg, typer.echo, load_cached=False)  # says so when numba compiles
        sim = Simulation(crane, run(model, settings), motion, radius, slew_angle)
        res = sim.result
        with StagedOutput(out) as stage:
            stage.write_csv("history.csv", sim.history_columns)
            if not no_plots:
                for name, fig in sim.plot().items():
                    stage.save_figure(name, fig)
            else:  # an earlier run's figures would sit beside this run's history as current
                from .io.figure_names import HISTORY_FIGURE_NAMES

                for name in HISTORY_FIGURE_NAMES:
                    stage.remove(name)
    print_summary(res, out, cfg, plots=not no_plots, points=points, pads=sim.pad_forces_N)


@app.command()
@guarded
def modes(
    config: Optional[Path] = typer.Argument(None, help="Crane YAML (default: built-in COLES 930)."),
    load: Optional[float] = typer.Option(None, "--load", help="Hook load in kN of the loaded crane (default: motion.hook_load_kN)."),
    step_deg: float = typer.Option(15.0, "--step-deg", help="Boom-angle step of loaded_modes.csv in deg."),
    out: Path = typer.Option(Path("out/modes"), "--out", help="Output directory."),
):
    """Natural frequencies of the boom alone and of the loaded crane at rest, with the boom's
    buckling load factor at each angle (for boom.theory second_order the stressed frequencies
    about the sagged equilibrium).

    \b
    Writes into --out DIR and prints:
      boom_modes.csv      per mode family (axial; bending of the foot span A0-A; bending of
                          the tip span A-C): full-FE frequencies [Hz] and the reduced set's
      loaded_modes.csv    theta_deg, radius_m, f1_Hz, f2_Hz, ... of the crane with the hook
                          load at rest, every --step-deg over motion.working_range_deg
                          (f1: the load swing; the others: boom modes),
                          buckling_load_factor (lambda_cr of the boom's axial force
                          at rest) and buckling_ratio = 1/lambda_cr

    \b
    Defaults: CONFIG = the built-in COLES 930; --load = motion.hook_load_kN.
    Exit codes: 0 done, 2 bad option or config.

    \b
    Example:
      crane-chart modes configs/coles930.yaml --load 32.4 --step-deg 5 --out out/modes
    """
    _one_blas_thread()
    import numpy as np

    from .api import load_crane
    from .io.commit import StagedOutput, ensure_writable_dir

    crane = load_crane(config)
    cfg = crane.cfg
    load_kN = crane.check_load(load, {"load": "--load"})
    if not (step_deg > 0 and math.isfinite(step_deg)):
        _bad("--step-deg", step_deg, "must be a positive number of degrees")
    lo, hi = cfg.motion.working_range_deg
    n_angles = (hi - lo) / step_deg + 1
    if n_angles > MAX_MODE_ANGLES:
        _bad("--step-deg", step_deg, f"gives {n_angles:.3g} boom angles over {lo:g}..{hi:g} deg; at "
                                     f"most {MAX_MODE_ANGLES} (a step of at least "
                                     f"{(hi - lo) / (MAX_MODE_ANGLES - 1):.3g} deg)")
    ensure_writable_dir(out)
    angles = np.unique(np.append(np.arange(lo, hi, step_deg), hi))
    result = crane._modes(load_kN, angles, {"load": "--load"})
    boom, loaded = result.boom, result.loaded
    with StagedOutput(out) as stage:
        stage.write_csv("boom_modes.csv", boom)
        stage.write_csv("loaded_modes.csv", loaded)
    typer.echo(f"{cfg.name}: boom alone (fixed-interface modes, full FE vs reduced set)")
    typer.echo(boom.to_string(index=False, float_format=lambda v: f"{v:9.3f}"))
    typer.echo(f"\nloaded crane at rest, hook load {load_kN:g} kN (boom theory "
               f"{cfg.boom.theory}; buckling_load_factor = λ_cr of the boom's axial force at rest)")
    typer.echo(loaded.to_string(index=False, float_format=lambda v: f"{v:9.3f}"))
    typer.echo(f"\nwrote {out}/boom_modes.csv and {out}/loaded_modes.csv")


#: Items of one comma-separated option at most (--radii, --times and --loads obey the
#: config's own limits on top; docs/limits.md).
MAX_OPTION_ITEMS = 500
#: Extra hook loads of --loads (each is a safe-luffing search at every radius).
MAX_EXTRA_LOADS = 20


def _csv_floats(text: Optional[str], key: str) -> Optional[list[float]]:
    if text is None:
        return None
    if text.count(",") >= MAX_OPTION_ITEMS:
        _bad(key, text[:40] + "...", f"at most {MAX_OPTION_ITEMS} comma-separated numbers")
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        _bad(key, text, "expected comma-separated numbers, e.g. 30,10")
    if not vals or not all(math.isfinite(v) and v > 0 for v in vals):
        _bad(key, text, "expected positive numbers")
    return vals


def _extra_loads(text: Optional[str], key: str = "--loads") -> Optional[list[float]]:
    """--loads: hook loads in kN, within the bounds of motion.hook_load_kN, each given once,
    at most MAX_EXTRA_LOADS."""
    from .config.checks import first_duplicate

    vals = _csv_floats(text, key)
    if vals is None:
        return None
    if len(vals) > MAX_EXTRA_LOADS:
        _bad(key, text[:60], f"{len(vals)} loads: at most {MAX_EXTRA_LOADS} (docs/limits.md)")
    for v in vals:
        _plausible(key, v, "motion.hook_load_kN")
    dup = first_duplicate(vals)
    if dup is not None:
        _bad(key, text[:60], f"the load {vals[dup[0]]:g} kN is given twice; give each once")
    return vals


@app.command()
@guarded
def sweep(
    configs: Optional[List[Path]] = typer.Argument(None, help="Crane YAML files (default: built-in COLES 930)."),
    times: Optional[str] = typer.Option(None, "--times", help="Motion times in s, e.g. 30,10 (default: config)."),
    directions: Optional[str] = typer.Option(None, "--directions", help="up,down: the luffing directions of the chart, full range and operator motions (default: config)."),
    radii: Optional[str] = typer.Option(None, "--radii", help="Chart radii in m, e.g. 4,6,8 (default: config)."),
    tolerance_kN: Optional[float] = typer.Option(None, "--tolerance-kN", help="Width in kN of the final bracket of each tipping load (default: chart.tolerance_kN)."),
    jobs: Optional[int] = typer.Option(None, "--jobs", help="Worker processes (default: all cores)."),
    rigid: bool = typer.Option(False, "--rigid", help="Rigid boom (the exact rigid chart, fast)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Output directory; one folder per config "
                                       "(default: charts; with --check: none, compare only)."),
    check: Optional[Path] = typer.Option(None, "--check", help="Compare with the stored charts in DIR; "
                                         "exit 1 beyond tolerance. A check never writes into DIR: "
                                         "without --out nothing is written, --out DIR is refused."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress or summary output (errors only)."),
    chart_scale: str = typer.Option("auto", "--chart-scale", help="Capacity axis of load_chart.png: auto, linear or log."),
    motion: Optional[str] = typer.Option(None, "--motion", help="One motion definition alone (load_chart_<motion>.csv): full, from_radius, to_radius, lmi_stop (default: every definition of chart.covered_motions; docs/operator_motions.md)."),
    lmi: bool = typer.Option(False, "--lmi", help="Also write lmi_table.csv/png (cylinder pressures)."),
    safe_luffing: bool = typer.Option(False, "--safe-luffing", help="Also write safe_luffing_time.csv/png."),
    loads: Optional[str] = typer.Option(None, "--loads", help="Extra hook loads in kN for --safe-luffing, e.g. 40,60."),
    report: bool = typer.Option(False, "--report", help="Also write report.html (self-contained)."),
    slew: Optional[str] = typer.Option(None, "--slew", help="Slewing sectors: front,rear,left,right,360, angles (90) or ranges (30:60) in deg; needs a footprint section."),
    slew_motion: bool = typer.Option(False, "--slew-motion", help="Also the slewing chart slew_chart.csv/png (the slewing section's slew with the load swinging); its curves join the envelope and the rated chart (docs/slewing_motion.md)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", envvar="FLEXCRANE_SCHEDULER", help="Dask scheduler address, e.g. tcp://HOST:8786 (default: local process pool)."),
    wind: Optional[str] = typer.Option(None, "--wind", help="Wind speeds in m/s, e.g. 0,9.8,13.9: one chart per speed (the config's wind section gives areas and drag coefficients) and their family summary with the envelope over the speeds (docs/load_cases.md)."),
    outriggers: bool = typer.Option(False, "--outriggers", help="Also write outrigger_loads.csv/png: the largest pad force and ground pressure per radius, sector (--slew, default front,left,rear,right,360) and curve at the rated load; needs a footprint (docs/lift_planning.md)."),
):
    """Tipping-load charts: static, dynamic (per motion definition, time and direction), envelope, rated.

    For every config, every motion definition of chart.covered_motions (the paper's full-range
    luffing, start at R, stop at R, LMI stop at R; --motion: one alone), every motion time and
    direction of the config (or of --times and --directions) and every chart radius: the
    smallest hook load that tips the crane, to within --tolerance-kN; the envelope is the
    lowest of all, and every luffing column of the rated chart the lowest of its definitions
    at that speed (never above static); rated loads follow the config's rating basis
    (chart.safety_factor or chart.stability_percent, capped at chart.structural_limit_kN).
    Progress is printed per batch of simulations (--quiet: none).

    \b
    Writes into --out DIR/<config file name>/ (all files or none, per config):
      load_chart.csv      one row per curve and radius: motion definition, tipping_load_kN,
                          rated_load_kN, governing curve, bracket, fragility, validity flags,
                          rating basis (with what the envelope covers)
      load_chart.png      capacity [kN, t] vs radius [m], flagged points marked
      rated_chart.csv     manufacturers' form: radius rows x configurations, t and kN,
                          step rule; '#' header lines give the basis (read with comment='#')
      rated_chart.png     the same as a printed table (rows: radius, boom angle, hook height)
      range_diagram.png   hook height vs radius, the boom at every chart radius, rated loads
      manifest.json       config hash, settings, rating basis, simulation counts
      run_log.json        wall times (ignored by git: the tracked files stay reproducible)
    The folder is replaced as a whole and holds this run's files only: an earlier run's
    extras and report go; an entry crane-chart did not write (a file of yours, a link, a
    mount) is refused before any work (exit 2; docs/robustness.md).

    \b
    Defaults: CONFIG = the built-in COLES 930; times, directions, radii and tolerance from the
    config's motion and chart sections; --jobs = all cores; --out = charts (with --check and
    no --out: compare only, nothing written).
    Exit codes: 0 every chart made (and matching with --check); 1 a chart failed or differs
    from --check DIR beyond max(2 x tolerance, 0.5 %); 2 bad input; 130 interrupted.

    \b
    Example:
      crane-chart sweep configs/coles930.yaml --jobs 2
      crane-chart sweep configs/*.yaml --out artifacts --check charts --quiet
    """
    from .run.executor_dask import ExecutorError
    from .run.sweep import run_sweep

    if motion is not None:
        _check_motion(motion)
    if tolerance_kN is not None and not (math.isfinite(tolerance_kN) and tolerance_kN > 0):
        _bad("--tolerance-kN", tolerance_kN, "must be a positive number of kN")
    if jobs is not None and jobs < 1:
        _bad("--jobs", jobs, "must be at least 1")
    if chart_scale not in ("auto", "linear", "log"):
        _bad("--chart-scale", chart_scale, "allowed: auto, linear, log")
    if scheduler is not None and not re.fullmatch(r"(tcp|tls|inproc|ucx|ws|wss)://\S+", scheduler):
        _bad("--scheduler", scheduler, "expected a Dask scheduler address such as tcp://HOST:8786 "
             "(also from FLEXCRANE_SCHEDULER)")
    try:
        code = run_sweep(configs or [None], times=_csv_floats(times, "--times"),
                         directions=_directions(directions), radii=_csv_floats(radii, "--radii"),
                         tolerance_kN=tolerance_kN, jobs=jobs, rigid=rigid, out=out, check=check,
                         quiet=quiet, echo=typer.echo, err=_err, chart_scale=chart_scale,
                         motion=motion, lmi=lmi, safe_luffing=safe_luffing,
                         loads_kN=_extra_loads(loads), report=report,
                         slew=slew, scheduler=scheduler or None, slew_motion=slew_motion,
                         wind=_wind_speeds(wind), outriggers=outriggers)
    except ExecutorError as exc:
        _err(str(exc))
        raise typer.Exit(EXIT_FAILED)
    raise typer.Exit(code)


def _wind_speeds(text: Optional[str]) -> Optional[list[float]]:
    """``--wind``: comma-separated wind speeds in m/s, each >= 0, no repeats."""
    if text is None:
        return None
    from .config.values import PLAUSIBLE

    lo, hi = PLAUSIBLE["wind.speed_m_s"]
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        vals = []
    if not vals or not all(math.isfinite(v) and lo <= v <= hi for v in vals):
        _bad("--wind", text, f"expected comma-separated wind speeds in m/s from {lo:g} to {hi:g}, "
                             f"e.g. 0,9.8,13.9")
    if len(set(vals)) != len(vals):
        _bad("--wind", text, "a wind speed is given twice; give each once")
    return vals


def _check_motion(motion: str) -> None:
    from .api import check_motion_kind

    check_motion_kind(motion, "--motion")


@app.command("luffing-time")
@guarded
def luffing_time(
    config: Optional[Path] = typer.Argument(None, help="Crane YAML (default: built-in COLES 930)."),
    radii: Optional[str] = typer.Option(None, "--radii", help="Chart radii in m (default: config)."),
    loads: Optional[str] = typer.Option(None, "--loads", help="Hook loads in kN besides the static chart's rated load."),
    motion: str = typer.Option("full", "--motion", help="full, from_radius, to_radius, lmi_stop."),
    directions: Optional[str] = typer.Option(None, "--directions", help="up,down for --motion full (default: config)."),
    rigid: bool = typer.Option(False, "--rigid", help="Rigid boom."),
    jobs: Optional[int] = typer.Option(None, "--jobs", help="Worker processes (default: all cores)."),
    out: Path = typer.Option(Path("out/luffing_time"), "--out", help="Output directory."),
):
    """Shortest safe motion time (fastest luffing) per radius and load.

    For every chart radius and load (the static chart's rated load, then --loads) and every
    direction (or the one of --motion): the shortest motion time T between
    safe_luffing.shortest_time_s and longest_time_s for which the rear-jack reaction F_A stays
    >= safe_luffing.margin_kN over the part of the motion that decides the radius, by a
    conservative bracket search on T (docs/safe_luffing.md). Where the margin is not monotone
    in T the row says so.

    \b
    Writes into --out DIR (all files or none):
      safe_luffing_time.csv  one row per motion, direction, radius and load: shortest_time_s
                             (inf: unsafe at every time considered), bracket_low_s, the
                             stroke and boom speeds, status, non_monotone, validity flags of
                             the run at that time
      safe_luffing_time.png  shortest safe T [s] vs radius [m], one line per direction and
                             load; flagged points marked
    A line per row is printed.

    \b
    Defaults: CONFIG = the built-in COLES 930; --radii = chart.radii_m; --directions =
    motion.directions; --motion full; --jobs = all cores; --out out/luffing_time.
    Exit codes: 0 done, 1 numerical failure, 2 bad option or config, 130 interrupted.

    \b
    Example:
      crane-chart luffing-time configs/coles930.yaml --radii 8,12,16 --loads 40,60
    """
    from .api import load_crane
    from .charts.chart import assemble_chart, with_overrides
    from .charts.plan import BuiltCrane
    from .charts.preflight import preflight
    from .dynamics.warm_up import ensure_compiled
    from .io.commit import StagedOutput, ensure_writable_dir
    from .io.layout import provenance
    from .io.operator_figures import safe_luffing_figure
    from .run.extras import ExtrasError, safe_luffing_table

    _check_motion(motion)
    if jobs is not None and jobs < 1:
        _bad("--jobs", jobs, "must be at least 1")
    extra = _extra_loads(loads)
    base = load_crane(config, rigid=rigid)  # the checks of validate, before any work
    cfg = with_overrides(base.cfg, directions=_directions(directions),
                         radii_m=_csv_floats(radii, "--radii"))
    crane = BuiltCrane(cfg, base.built.model, base.built.rigid)
    preflight(cfg, crane.run_model)  # with the overridden radii: the same checks again
    ensure_writable_dir(out)
    chart = assemble_chart(crane, [])
    ensure_compiled([crane.run_model], cfg, typer.echo)  # once, before the workers start
    try:
        df = safe_luffing_table(crane, chart, motion, extra, jobs)
    except ExtrasError as exc:
        _err(str(exc))
        raise typer.Exit(EXIT_FAILED)
    sl = cfg.safe_luffing
    stamp = provenance(config, base.config_sha256, crane.run_model.rigid, cfg.boom.theory)
    fig = safe_luffing_figure(df, dict(stamp, crane_name=cfg.name, margin_kN=sl.margin_kN, ramp_s=sl.ramp_s,
                                       shortest_time_s=sl.shortest_time_s,
                                       longest_time_s=sl.longest_time_s))
    with StagedOutput(out) as stage:
        stage.write_csv("safe_luffing_time.csv", df, float_format="%.6g")
        stage.save_figure("safe_luffing_time.png", fig)
    typer.echo(f"{cfg.name}: shortest safe full-range motion time, F_A >= {sl.margin_kN:g} kN")
    for _, r in df.iterrows():
        typer.echo(f"  {r.motion:11s} {r.direction:4s} R = {r.radius_m:5.2f} m  W = {r.load_kN:8.2f} kN"
                   f"  T >= {r.shortest_time_s:8.3g} s  {r.status}")
    typer.echo(f"wrote {out}/safe_luffing_time.csv and safe_luffing_time.png")


@app.command("lift-check")
@guarded
def lift_check(
    config: Optional[Path] = typer.Argument(None, help="Crane YAML (default: built-in COLES 930)."),
    lift: Optional[Path] = typer.Option(None, "--lift", help="Lift file (YAML): load_kN, hook_block_kN, slings_kN, rigging_kN, radius_m, slew, luffing_time_s, slew_time_s, description; options override it."),
    load: Optional[str] = typer.Option(None, "--load", help="The load in kN (without hook block and rigging)."),
    hook_block: Optional[str] = typer.Option(None, "--hook-block", help="Hook block weight in kN (default 0)."),
    slings: Optional[str] = typer.Option(None, "--slings", help="Slings weight in kN (default 0)."),
    rigging: Optional[str] = typer.Option(None, "--rigging", help="Other rigging (shackles, spreader) in kN (default 0)."),
    radius: Optional[str] = typer.Option(None, "--radius", help="Radius in m, or a path FROM:TO (8:12)."),
    slew: Optional[str] = typer.Option(None, "--slew", help="Slew range: front, left, rear, right, 360, an angle (90) or FROM:TO in deg (default: the boom over the front)."),
    luffing_time: Optional[str] = typer.Option(None, "--luffing-time", help="Full-range luffing time(s) in s the operator's speed corresponds to, e.g. 30 or 30,10 (default: motion.times_s)."),
    slew_time: Optional[str] = typer.Option(None, "--slew-time", help="Also the slew through the slew range in this time (s), the load swinging."),
    mat_size: Optional[str] = typer.Option(None, "--mat-size", help="The mat under every pad for this lift: a side in m (1.2) or LxW (1.2x0.9) (default: pads.bearing_size_m)."),
    allowed_pressure: Optional[str] = typer.Option(None, "--allowed-pressure", help="The site's allowed ground bearing pressure in kPa (default: pads.allowed_pressure_kPa)."),
    rigid: bool = typer.Option(False, "--rigid", help="Rigid boom."),
    as_json: bool = typer.Option(False, "--json", help="Print the check as JSON (for other tools)."),
):
    """Check one lift: GO or NO-GO against the crane's rating (docs/lift_planning.md).

    The load counts with its hook block, slings and rigging. At every radius of the path and
    for every case the chart covers (at rest over the slew range; each luffing motion of
    chart.covered_motions at the luffing time(s); with --slew-time the slew itself): the
    tipping load, the rated load by the chart's rating basis and the utilisation. Printed:
    the verdict, the utilisation and governing case, the stability margin, the largest pad
    force and ground pressure, the validity flags (--json: the same as JSON).

    \b
    Exit codes: 0 GO; 3 NO-GO (a utilisation above 100 %, a validity flag at the lift's
    load, or a ground pressure above pads.allowed_pressure_kPa); 2 bad input; 1 failure.
    Example:
      crane-chart lift-check configs/coles930.yaml --load 38 --hook-block 2 --radius 10 --slew 0:90
    """
    from .cli_lift_check import run_lift_check

    options = dict(load_kN=load, hook_block_kN=hook_block, slings_kN=slings, rigging_kN=rigging,
                   radius_m=radius, slew=slew, luffing_time_s=luffing_time, slew_time_s=slew_time,
                   mat_size_m=mat_size, allowed_pressure_kPa=allowed_pressure)
    raise typer.Exit(run_lift_check(config, lift, options, rigid, as_json))


@app.command()
@guarded
def report(
    folder: Path = typer.Argument(..., help="A chart folder (charts/<crane>) or a folder of them (charts/)."),
    config: Optional[Path] = typer.Option(None, "--config", help="Crane YAML (default: the one named in the manifest)."),
    no_checks: bool = typer.Option(False, "--no-checks", help="Do not run the quick self-checks."),
):
    """Write report.html per crane folder: a self-contained page to hand on.

    FOLDER is one crane's chart folder (charts/coles930, with manifest.json) or a folder of
    them (charts/: one report per crane; a family folder: one per member). The report reads the
    folder's load_chart*.csv, rated_chart*.csv, manifest*.json, the PNG figures and the extras'
    tables, and the crane description named in the manifest (or --config), and runs quick
    self-checks on the crane's model (docs/report.md).

    Nothing is trusted: every file the report uses is read as a regular file (no link, FIFO or
    device) and checked against the manifest's files_sha256; the crane description against
    config_sha256 (a family member also against crane_sha256). A mismatch, a file no manifest
    lists, or an entry crane-chart did not write: exit 2 naming it, no report written
    (docs/robustness.md). It takes the lock a sweep writing the folder takes.

    \b
    Writes into each crane folder:
      report.html   provenance (versions, config hash, dates), the rated chart as printed,
                    the tipping loads per curve, every figure (embedded as base64 PNG: no
                    external link), the validity flags in words, the checks run, the inputs
                    and every assumption

    \b
    Defaults: the crane description of the manifest; checks on (--no-checks: none, faster).
    Exit codes: 0 written, 1 the folder is in use by a sweep or a check failed numerically,
    2 not a chart folder, a bad option, or a file that does not verify.

    \b
    Example:
      crane-chart sweep configs/coles930.yaml --lmi --safe-luffing
      crane-chart report charts/coles930
    """
    from .io.report import ReportError, chart_folders, write_reports

    if not folder.is_dir():
        _bad("FOLDER", str(folder), "must be an existing chart folder")
    folders = chart_folders(folder)
    if not folders:
        _bad("FOLDER", str(folder), "holds no manifest.json (run crane-chart sweep first)")
    try:  # every file verified against its manifest; one that does not: no report at all
        paths = write_reports(folders, config_path=config, run_checks=not no_checks)
    except ReportError as exc:
        _err(str(exc))
        raise typer.Exit(EXIT_BAD_INPUT)
    for path in paths:
        typer.echo(f"wrote {path}")


def _directions(text: Optional[str]) -> Optional[list[str]]:
    if text is None:
        return None
    vals = [v.strip() for v in text.split(",") if v.strip()]
    if not vals or any(v not in ("up", "down") for v in vals):
        _bad("--directions", text, "allowed: up, down (comma-separated)")
    return vals


def _one_blas_thread() -> None:
    """One OpenBLAS thread for a one-process command (``validate``, ``simulate``, ``modes``),
    unless the user chose (docs/speed.md, Start-up): its dense problems are small (≤ 23 DOFs),
    starting the thread pool alone costs about 40 ms, and on a busy machine a small product
    waits for the pool's threads (``simulate --time 10`` whole process 0.87× with one thread,
    docs/speed.md). Only before numpy is first imported (it reads the setting when it loads)."""
    if "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


@app.command()
@guarded
def validate(configs: List[Path] = typer.Argument(..., help="Crane YAML files to check.")):
    """Check crane descriptions without simulating.

    Prints 'FILE: ok (crane name)' per valid file and one line per problem otherwise, naming
    the config key, the value and what is allowed. Writes nothing.

    \b
    Exit codes: 0 all valid, 2 any invalid, 1 a file could not be checked (internal error).
    Example:
      crane-chart validate configs/*.yaml
    """
    _one_blas_thread()
    from .charts.preflight import preflight_model, preflight_problems
    from .config.messages import ConfigError
    from .config.family import load_any

    bad = failed = 0
    for path in configs:
        try:
            cranes = load_any(path)  # a crane, or every member of a family file
            for name, cfg in cranes:
                problems = preflight_problems(cfg, preflight_model(cfg))
                if problems:
                    raise ConfigError([f"{name}: {p}" if len(cranes) > 1 else p for p in problems],
                                      str(path))
        except ConfigError as exc:
            bad += 1
            for line in str(exc).splitlines():
                _err(line)
            continue
        except Exception as exc:  # a bug for this file only: report it by name, go on
            failed += 1
            _err(f"{path}: internal error: {type(exc).__name__}: {exc} (run with --debug)")
            if _STATE["debug"]:
                raise
            continue
        if len(cranes) == 1:
            typer.echo(f"{path}: ok ({cranes[0][1].name})")
        else:  # a family file: one line for the file
            typer.echo(f"{path}: ok (family of {len(cranes)} cranes: "
                       f"{', '.join(n.split('/', 1)[-1] for n, _ in cranes)})")
    if bad:
        raise typer.Exit(EXIT_BAD_INPUT)
    if failed:
        raise typer.Exit(EXIT_FAILED)


@app.command()
def schema():
    """Print the JSON Schema (draft 2020-12) of the crane description (for editors and validators).

    Writes the schema to standard output; nothing else.

    \b
    Exit codes: 0.
    Example:
      crane-chart schema > crane.schema.json
    """
    from .config.json_schema import crane_json_schema

    typer.echo(json.dumps(crane_json_schema(), indent=2, ensure_ascii=False))


#: the exit code of the command, for :func:`_leave_without_teardown`
_EXIT: dict = {}


def console_main() -> None:
    """The ``crane-chart`` console script: :data:`app`, then leave the process without the
    interpreter's teardown (docs/speed.md, issue 22 round 3: ≈ 0.2 s of freeing numba's and
    LLVM's objects per process)."""
    import atexit

    atexit.register(_leave_without_teardown)  # runs last: after the handlers of the run
    try:
        app()
    except SystemExit as stop:
        _EXIT["code"] = stop.code
        raise


def _leave_without_teardown() -> None:
    """Last exit handler: flush the standard streams and end the process with the command's
    exit code. The threads have been joined and every other handler of the run has run
    (they are last in, first out); what is skipped is freeing the modules' objects (numba's
    compiled functions, LLVM, numpy's), which the operating system does at once."""
    if "code" not in _EXIT:  # not a normal end (an uncaught exception): Python's own exit
        return
    code = _EXIT["code"]
    if code is None:
        code = 0
    elif not isinstance(code, int):
        return  # a message as exit "code": Python prints it; keep its own exit
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):
        return  # a closed pipe: let Python report it as it always does
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    console_main()
