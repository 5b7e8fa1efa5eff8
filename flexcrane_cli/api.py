"""The Python front door (docs/api.md): a crane loaded once, then simulated, charted and analysed
from a notebook with the same functions the command line uses.

    >>> import flexcrane_cli as fc
    >>> crane = fc.load_crane("configs/coles930.yaml")
    >>> run = crane.simulate(time_s=10, load_kN=32.4)
    >>> run.to_dataframe()[["t_s", "theta_deg", "F_A_N"]]

:func:`load_crane` runs every check of ``crane-chart validate`` (the same reader and the same
:func:`~flexcrane_cli.charts.preflight.preflight_problems`); bad arguments raise
:class:`ConfigError` naming the argument, numerical failures :class:`SimulationError`. The
command line (:mod:`.cli`) calls :func:`run_settings` with its option names, so that both
explain a bad value the same way.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

from .charts.plan import BuiltCrane
from .config.messages import ConfigError
from .dynamics.simulate import SimulationError

__all__ = ["Chart", "ConfigError", "Crane", "LiftOff", "Modes", "Simulation", "SimulationError",
           "SlewSimulation", "load_crane", "run_settings", "slew_settings"]

#: The argument names of :meth:`Crane.simulate`, as messages name them.
ARGUMENTS = dict(time="time_s", load="load_kN", direction="direction", ramp="ramp_s",
                 profile="profile", motion="motion", radius="radius_m")


def load_crane(path: str | Path | None = None, *, rigid: bool = False) -> "Crane":
    """The crane of a YAML description (None: the built-in COLES 930), checked as
    ``crane-chart validate`` checks it; ``rigid``: every run with a rigid boom."""
    import hashlib

    from .config.family import load_any
    from .config.reading import read_config_bytes

    data = read_config_bytes(path)  # read once: the stamp's hash is of the parsed bytes
    cranes = load_any(path, data)  # the reader of validate and sweep: one verdict
    if len(cranes) != 1 or "/" in cranes[0][0]:
        raise ConfigError([f"a chart family of {len(cranes)} cranes, not one crane: this takes "
                           f"one crane description (give the family's base or write one "
                           f"member out; crane-chart sweep and validate take families)"],
                          str(path))
    crane = Crane.from_config(cranes[0][1], rigid=rigid, source=path)
    return replace(crane, config_sha256=hashlib.sha256(data).hexdigest())


def _bad(names: dict, arg: str, value, allowed: str):
    raise ConfigError([f"{names.get(arg, arg)}: {value!r}: {allowed}"])


def _plausible(names: dict, arg: str, value: float, config_key: str) -> None:
    """An argument overriding a config value obeys the same plausibility bounds."""
    from .config.values import PLAUSIBLE

    lo, hi = PLAUSIBLE[config_key]
    if not lo <= value <= hi:
        _bad(names, arg, value, f"outside the plausible range {lo:g} .. {hi:g} of {config_key} "
                                f"(docs/robustness.md, plausibility bounds)")


def _boom_holds(crane: "Crane", load_kN: float, name: str) -> None:
    """The boom at rest does not buckle under the hook load anywhere in the working range
    (λ_cr > 1 at its steepest angle, docs/standing.md): ConfigError naming the argument."""
    from .charts.standing import hook_load_problem

    th = math.radians(crane.cfg.motion.working_range_deg[1])
    problems = hook_load_problem(crane.built.model, load_kN, th, name)
    if problems:
        raise ConfigError(problems)


def check_slew_angle(value, name: str = "slew_angle_deg") -> float:
    """A slew angle in degrees (the pad forces of a luffing run): a finite number."""
    try:
        angle = float(value)
    except (TypeError, ValueError):
        angle = math.nan
    if not math.isfinite(angle) or abs(angle) > 720:
        raise ConfigError([f"{name}: {value!r}: a slew angle in degrees, -720 to 720 (0: the "
                           f"boom over the front, positive towards the left)"])
    return angle


def check_motion_kind(motion: str, name: str = "motion") -> None:
    from .dynamics.motion import MOTION_KINDS

    if motion not in MOTION_KINDS:
        raise ConfigError([f"{name}: {motion!r}: allowed: {', '.join(MOTION_KINDS)}"])


def operator_options(cfg, motion: str, radius_m: float | None, names: dict | None = None) -> dict:
    """Run-settings overrides of an operator motion at ``radius_m`` (empty for the full motion)."""
    from .dynamics.motion import MOTION_DIRECTION
    from .geometry.linkage import CraneGeometry

    names = names or ARGUMENTS
    check_motion_kind(motion, names.get("motion", "motion"))
    if motion == "full":
        if radius_m is not None:
            _bad(names, "radius", radius_m, f"only with an operator {names.get('motion', 'motion')} "
                                            f"(from_radius, to_radius, lmi_stop)")
        return {}
    geo = CraneGeometry.from_config(cfg)
    lo, hi = cfg.motion.working_range_deg
    r_lo, r_hi = (float(geo.radius_m(math.radians(a))) for a in (hi, lo))
    if radius_m is None or not (math.isfinite(radius_m) and r_lo < radius_m < r_hi):
        _bad(names, "radius", radius_m, f"{names.get('motion', 'motion')} {motion} needs a radius "
                                        f"inside the working range, {r_lo:.2f} < R < {r_hi:.2f} m")
    return dict(motion_kind=motion, theta_chart_rad=float(geo.theta_at_radius(radius_m)),
                direction=MOTION_DIRECTION[motion])


def lift_off_inputs(crane: "Crane", radius_m: float | None, load_kN: float | None,
                    names: dict | None = None):
    """The checked (radius, load, :class:`~dynamics.lift_off.Hoist`) of a lift-off
    (docs/load_cases.md §3); ConfigError naming the argument or the config section."""
    from .dynamics.lift_off import Hoist
    from .geometry.linkage import CraneGeometry

    names = names or ARGUMENTS
    cfg = crane.cfg
    if getattr(cfg, "hoist", None) is None:
        _bad(names, "motion", "lift_off", "needs the config's hoist section (hook_speed_m_s, "
                                          "rope_axial_stiffness_N, parts_of_line; docs/load_cases.md)")
    geo = CraneGeometry.from_config(cfg)
    lo, hi = cfg.motion.working_range_deg
    r_lo, r_hi = (float(geo.radius_m(math.radians(a))) for a in (hi, lo))
    if radius_m is None or not (math.isfinite(radius_m) and r_lo <= radius_m <= r_hi):
        _bad(names, "radius", radius_m, f"{names.get('motion', 'motion')} lift_off needs the radius "
                                        f"of the boom, inside the working range, {r_lo:.2f} <= R <= "
                                        f"{r_hi:.2f} m")
    load_kN = cfg.motion.hook_load_kN if load_kN is None else load_kN
    if not math.isfinite(load_kN) or load_kN <= 0:
        _bad(names, "load", load_kN, "the hook load must be a positive number of kN")
    _plausible(names, "load", load_kN, "motion.hook_load_kN")
    return float(radius_m), float(load_kN), Hoist.from_config(cfg)


def run_settings(crane: "Crane", time_s: float = 10.0, load_kN: float | None = None,
                 direction: str = "up", ramp_s: float | None = None, profile: str | None = None,
                 motion: str = "full", radius_m: float | None = None, names: dict | None = None):
    """The validated :class:`~dynamics.simulate.RunSettings` of one run of ``crane``: the
    config's defaults (hook load, ramp rule, profile, solver) overridden by the arguments;
    the output grid is checked against its resource bound. A bad value raises ConfigError
    naming the argument as ``names`` calls it (default: the Python argument names)."""
    from .dynamics.simulate import output_times_s, settings_from_config

    names = names or ARGUMENTS
    cfg = crane.cfg
    if direction not in ("up", "down"):
        _bad(names, "direction", direction, "allowed: up, down")
    if not math.isfinite(time_s) or time_s <= 0:
        _bad(names, "time", time_s, "the motion time must be a positive number of seconds")
    _plausible(names, "time", time_s, "motion.times_s[]")
    load_kN = cfg.motion.hook_load_kN if load_kN is None else load_kN
    if not math.isfinite(load_kN) or load_kN <= 0:
        _bad(names, "load", load_kN, "the hook load must be a positive number of kN")
    _plausible(names, "load", load_kN, "motion.hook_load_kN")
    _boom_holds(crane, load_kN, names.get("load", "load_kN"))
    ramp = cfg.ramp_s(time_s) if ramp_s is None else ramp_s
    if not (ramp > 0 and 2 * ramp < time_s):
        _bad(names, "ramp", ramp, f"ramps must be positive and their sum shorter than T = {time_s} s")
    if profile is not None and profile not in ("cycloidal", "trapezoidal"):
        _bad(names, "profile", profile, "allowed: cycloidal, trapezoidal")
    op = operator_options(cfg, motion, radius_m, names)
    direction = op.pop("direction", direction)
    settings = settings_from_config(cfg, motion_time_s=time_s, load_kN=load_kN, direction=direction,
                                    ramp_s=ramp, **({"profile": profile} if profile else {}), **op)
    output_times_s(crane.model, settings, key=names.get("time", "time_s"))
    return settings


#: The argument names of :meth:`Crane.slew`, as messages name them.
SLEW_ARGUMENTS = dict(time="time_s", load="load_kN", radius="radius_m", slew_from="slew_from_deg",
                      slew_to="slew_to_deg", ramp="ramp_s", motion="slew", profile="profile")


def slew_settings(crane: "Crane", radius_m: float | None, time_s: float = 10.0,
                  load_kN: float | None = None, slew_from_deg: float | None = None,
                  slew_to_deg: float | None = None, ramp_s: float | None = None,
                  names: dict | None = None, profile: str | None = None):
    """The validated :class:`~dynamics.slew_motion.SlewSettings` of one slew of ``crane``
    (docs/slewing_motion.md): from ``slew_from_deg`` to ``slew_to_deg`` (default
    ``slewing.from_to_deg``) in ``time_s`` with ramps ``ramp_s`` (default ``slewing.ramp_s``, else
    the luffing ramp rule), then ``operator_motions.dwell_s`` at rest, the boom at the chart
    radius ``radius_m``; ``profile`` (default ``motion.profile``): the ramps' shape. A bad value
    raises ConfigError naming the argument as ``names`` calls it."""
    from .charts.slew_chart import slew_problems
    from .dynamics.slew_motion import build_slew_crane, slew_settings_from_config
    from .dynamics.slew_simulate import SlewError, output_times_s
    from .geometry.footprint import footprint_from_config
    from .geometry.linkage import CraneGeometry

    names = names or SLEW_ARGUMENTS
    cfg = crane.cfg
    problems = slew_problems(cfg, names.get("motion", "slew"))
    if problems:
        raise ConfigError(problems)
    geo = CraneGeometry.from_config(cfg)
    lo, hi = cfg.motion.working_range_deg
    r_lo, r_hi = (float(geo.radius_m(math.radians(a))) for a in (hi, lo))
    if radius_m is None or not (math.isfinite(radius_m) and r_lo <= radius_m <= r_hi):
        _bad(names, "radius", radius_m, f"the slew needs the chart radius inside the working "
                                        f"range, {r_lo:.2f} <= R <= {r_hi:.2f} m")
    if not (math.isfinite(time_s) and time_s > 0):
        _bad(names, "time", time_s, "the slew time must be a positive number of seconds")
    _plausible(names, "time", time_s, "motion.times_s[]")
    load_kN = cfg.motion.hook_load_kN if load_kN is None else load_kN
    if not math.isfinite(load_kN) or load_kN <= 0:
        _bad(names, "load", load_kN, "the hook load must be a positive number of kN")
    _plausible(names, "load", load_kN, "motion.hook_load_kN")
    sl = cfg.slewing
    ends = []
    for arg, value, k in (("slew_from", slew_from_deg, 0), ("slew_to", slew_to_deg, 1)):
        if value is None:
            if sl is None:
                _bad(names, arg, value, "required without a slewing section in the config "
                                        "(slewing.from_to_deg)")
            value = sl.from_to_deg[k]
        if not math.isfinite(value) or abs(value) > 3600:
            _bad(names, arg, value, "a slew angle in degrees, at most 3600 in size")
        ends.append(float(value))
    ramp = (sl.ramp_s if sl is not None else cfg.ramp_s(time_s)) if ramp_s is None else ramp_s
    if not (math.isfinite(ramp) and ramp > 0 and 2 * ramp < time_s):
        _bad(names, "ramp", ramp, f"ramps must be positive and their sum shorter than the slew "
                                  f"time {time_s:g} s")
    if profile is not None and profile not in ("cycloidal", "trapezoidal"):
        _bad(names, "profile", profile, "allowed: cycloidal, trapezoidal")
    st = slew_settings_from_config(cfg, radius_m, time_s, load_kN, slew_from_rad=math.radians(ends[0]),
                                   slew_to_rad=math.radians(ends[1]), ramp_s=ramp, profile=profile)
    try:
        output_times_s(build_slew_crane(crane.model, footprint_from_config(cfg), radius_m, cfg,
                                        sl.lateral_modes if sl is not None else 0), st)
    except SlewError as exc:
        _bad(names, "time", time_s, str(exc))
    return st


@dataclass(frozen=True)
class Crane:
    """One crane, loaded and checked once: its description ``cfg`` and its model ``model`` (the
    one every run uses: rigid if the config's boom is, or if loaded with ``rigid=True``)."""

    built: BuiltCrane
    source: str | Path | None = None
    config_sha256: str | None = None  # of the bytes it was parsed from (load_crane)

    @classmethod
    def from_config(cls, cfg, rigid: bool = False, source=None) -> "Crane":
        """The crane of a validated config, after every check that needs its model, exactly
        those of ``crane-chart validate`` and ``sweep`` (:func:`charts.preflight.preflight_problems`:
        it stands, forwards and backwards, its boom stands, the hook hangs above the ground,
        numerical settings, output grids, the footprint's weights): ConfigError otherwise."""
        from .charts.preflight import preflight_problems

        built = BuiltCrane.build(cfg, rigid)
        problems = preflight_problems(cfg, built.run_model)
        if problems:
            raise ConfigError(problems, str(source) if source is not None else "")
        return cls(built, source)

    @property
    def cfg(self):
        return self.built.cfg

    @property
    def model(self):
        return self.built.run_model

    @property
    def name(self) -> str:
        return self.cfg.name

    @property
    def provenance(self) -> dict:
        """What every figure of this crane is stamped with (docs/figures.md)."""
        from .io.layout import provenance

        return provenance(self.source, self.config_sha256, self.model.rigid, self.cfg.boom.theory)

    def simulate(self, time_s: float = 10.0, load_kN: float | None = None, direction: str = "up",
                 *, motion: str = "full", radius_m: float | None = None,
                 ramp_s: float | None = None, profile: str | None = None,
                 slew_angle_deg: float = 0.0) -> "Simulation":
        """One luffing motion (docs/model.md §4): the full working range up or down in
        ``time_s`` seconds, or an operator ``motion`` (from_radius, to_radius, lmi_stop) at
        ``radius_m`` (docs/operator_motions.md). Defaults: the config's hook load, ramp rule
        and profile."""
        from .dynamics.simulate import simulate

        settings = run_settings(self, time_s, load_kN, direction, ramp_s, profile, motion,
                                radius_m)
        angle = check_slew_angle(slew_angle_deg)
        return Simulation(self, simulate(self.model, settings), motion, radius_m, angle)

    def slew(self, radius_m: float, time_s: float = 10.0, load_kN: float | None = None, *,
             slew_from_deg: float | None = None, slew_to_deg: float | None = None,
             ramp_s: float | None = None, profile: str | None = None) -> "SlewSimulation":
        """One slew with the load swinging (docs/slewing_motion.md): the boom at the chart radius
        ``radius_m``, the superstructure turning from ``slew_from_deg`` to ``slew_to_deg``
        (default ``slewing.from_to_deg``) in ``time_s``, then ``operator_motions.dwell_s`` at
        rest; flexible (in-plane and ``slewing.lateral_modes`` lateral modes) unless rigid."""
        from .dynamics.slew_motion import build_slew_crane
        from .dynamics.slew_simulate import simulate_slew
        from .geometry.footprint import footprint_from_config

        st = slew_settings(self, radius_m, time_s, load_kN, slew_from_deg, slew_to_deg, ramp_s,
                           profile=profile)
        sl = self.cfg.slewing
        cr = build_slew_crane(self.model, footprint_from_config(self.cfg), radius_m, self.cfg,
                              sl.lateral_modes if sl is not None else 0)
        return SlewSimulation(self, simulate_slew(cr, st))

    def lift_off(self, radius_m: float, load_kN: float | None = None) -> "LiftOff":
        """Lifting the load off the ground at ``radius_m`` (docs/load_cases.md §3): the boom at
        rest, the hook rising at the config's hoist.hook_speed_m_s from a slack rope."""
        from .dynamics.lift_off import simulate_lift_off

        radius_m, load_kN, hoist = lift_off_inputs(self, radius_m, load_kN)
        return LiftOff(self, simulate_lift_off(self.model, radius_m, load_kN, hoist))

    def lift_check(self, load_kN: float | None = None, *, hook_block_kN: float = 0.0,
                   slings_kN: float = 0.0, rigging_kN: float = 0.0, radius_m=None, slew=None,
                   luffing_time_s=None, slew_time_s: float | None = None, description: str = "",
                   mat_size_m=None, allowed_pressure_kPa: float | None = None,
                   names: dict | None = None):
        """One lift checked against the crane's rating (docs/lift_planning.md §3): the load
        with its hook block, slings and rigging, at ``radius_m`` (a radius or a path
        (from, to)), over the slew range ``slew`` (front, 360, 90, "0:90"; default: the boom
        over the front), at the operator's luffing time(s) (default motion.times_s) and, with
        ``slew_time_s``, slewing through the range; ``mat_size_m`` (a side, or (length,
        width)) and ``allowed_pressure_kPa``: this lift's mats and ground (default: the
        config's pads section). Returns a
        :class:`~flexcrane_cli.charts.lift_check.LiftCheck`: ``verdict`` GO / NO-GO,
        ``utilisation``, ``governing``, ``stability_margin``, ``largest_pad``, ``flags``,
        ``to_dict()``."""
        from .charts.lift_check import check_lift, lift_plan

        if isinstance(radius_m, (tuple, list)) and len(radius_m) == 2:
            radius_m = f"{radius_m[0]}:{radius_m[1]}"
        data = dict(load_kN=load_kN, hook_block_kN=hook_block_kN, slings_kN=slings_kN,
                    rigging_kN=rigging_kN, radius_m=radius_m, slew=slew,
                    luffing_time_s=luffing_time_s, slew_time_s=slew_time_s, description=description,
                    mat_size_m=mat_size_m, allowed_pressure_kPa=allowed_pressure_kPa)
        plan = lift_plan(self.cfg, {k: v for k, v in data.items() if v is not None}, names)
        return check_lift(self.built, plan)

    def modes(self, load_kN: float | None = None, angles_deg=None) -> "Modes":
        """Natural frequencies of the boom alone (full FE vs the reduced set) and of the loaded
        crane at rest over the boom angle, with the boom's buckling load factor (as
        ``crane-chart modes``); default: 31 angles over the working range. A load that buckles
        the boom at rest (λ_cr ≤ 1) raises ConfigError: its frequencies do not exist."""
        return self._modes(load_kN, angles_deg, ARGUMENTS)

    def check_load(self, load_kN: float | None, names: dict | None = None) -> float:
        """The hook load of a run or a modes table (None: motion.hook_load_kN), checked: a
        positive plausible number that does not buckle the boom at rest anywhere in the
        working range (docs/standing.md); ConfigError naming the argument otherwise."""
        names = names or ARGUMENTS
        load_kN = self.cfg.motion.hook_load_kN if load_kN is None else load_kN
        if not math.isfinite(load_kN) or load_kN <= 0:
            _bad(names, "load", load_kN, "the hook load must be a positive number of kN")
        _plausible(names, "load", load_kN, "motion.hook_load_kN")
        _boom_holds(self, load_kN, names.get("load", "load_kN"))  # no frequencies past buckling
        return load_kN

    def _modes(self, load_kN, angles_deg, names: dict) -> "Modes":
        import numpy as np

        from .dynamics.modal import boom_frequency_table, loaded_frequency_table

        load_kN = self.check_load(load_kN, names)
        lo, hi = self.cfg.motion.working_range_deg
        angles = np.linspace(lo, hi, 31) if angles_deg is None else np.asarray(angles_deg, float)
        model = self.built.model
        return Modes(boom_frequency_table(model), loaded_frequency_table(model, load_kN, angles))

    def chart(self, *, times_s=None, directions=None, radii_m=None, tolerance_kN=None,
              motion: str | None = None, jobs: int | None = 1) -> "Chart":
        """The load chart (as ``crane-chart sweep`` computes it, nothing written): the static,
        dynamic and envelope tipping loads and rated loads per radius, and the rated chart in
        the manufacturers' form. Defaults from the config's motion and chart sections (every
        definition of ``chart.covered_motions``; ``motion``: one alone);
        ``jobs``: worker processes (1: in this process)."""
        from .charts.chart import assemble_chart, with_overrides
        from .charts.curves import plan_curves, run_curve_safely
        from .run.executor import make_executor, run_all
        from .run.sweep import verify_capacities

        from .charts.preflight import preflight

        if motion is not None:
            check_motion_kind(motion)
        cfg = with_overrides(self.cfg, times_s, directions, radii_m, tolerance_kN)
        built = BuiltCrane(cfg, self.built.model, self.built.rigid)
        preflight(cfg, built.run_model)  # the overrides obey the checks of sweep
        if jobs != 1:  # compile (or load) once here, not in every worker (docs/install.md)
            from .dynamics.warm_up import ensure_compiled

            ensure_compiled([built.run_model, built.run_model.as_rigid()], cfg)
        results = run_all(make_executor(jobs), run_curve_safely, plan_curves(built, motion))
        failed = [r for r in results if "error" in r]
        if failed:
            raise SimulationError(f"{failed[0]['label']}: {failed[0]['error']}")
        chart = assemble_chart(built, [row for r in results for row in r["rows"]])
        verify_capacities(chart)
        return Chart(built, chart, motion, sum(r["n_simulations"] for r in results))


@dataclass(frozen=True)
class Simulation:
    """One run: ``result`` (:class:`~dynamics.simulate.SimulationResult`, arrays in SI units)."""

    crane: Crane
    result: object
    motion: str = "full"
    radius_m: float | None = None
    slew_angle_deg: float = 0.0  # where the boom luffs: the pad forces (docs/lift_planning.md)

    def to_dataframe(self):
        """The table of ``history.csv`` (one row per output step; docs/simulate.md, history.csv);
        with a footprint the four pad forces at ``slew_angle_deg`` (docs/lift_planning.md)."""
        import pandas as pd

        return pd.DataFrame(self.history_columns)

    @cached_property
    def history_columns(self) -> dict:
        """:meth:`to_dataframe`'s columns (name → array), computed once: ``simulate`` writes
        them without pandas (io/csv_table.py)."""
        from .charts.outriggers import pad_history_columns
        from .dynamics.response import history_columns

        cols = history_columns(self.result, self.crane.model)
        cols.update(pad_history_columns(self.crane.cfg, self.pad_forces_N))
        return cols

    @property
    def pad_forces_N(self):
        """The four pad forces (nt, 4) over the run at ``slew_angle_deg`` (None without a
        footprint or on a slope): from the joint forces at A0 and B0 (eq. (21)'s)."""
        from .charts.outriggers import pad_history_N, planar_slew_axis_loads

        if self.crane.cfg.footprint is None:
            return None
        V, M = planar_slew_axis_loads(self.crane.model, self.result.F_A0_N, self.result.F_B0_N)
        return pad_history_N(self.crane.cfg, math.radians(self.slew_angle_deg), V, M)

    def plot(self) -> dict:
        """The figures ``crane-chart simulate`` writes, by PNG file name (matplotlib Figures)."""
        import numpy as np

        from .dynamics.modal import loaded_frequency_table
        from .geometry.stations import boom_points
        from .io.figures import history_figures

        cfg, model, s = self.crane.cfg, self.crane.model, self.result.settings
        points = boom_points(cfg.plots.stations, cfg.station_names_m(), model.boom.fe.s_nodes)
        meta = dict(self.crane.provenance, load_kN=s.load_kN, motion_time_s=s.motion_time_s,
                    direction=s.direction, crane_name=cfg.name, rigid=model.rigid,
                    node_stations={p.node: station_text(p) for p in points})
        if self.motion != "full":
            meta["direction"] = f"{s.direction} ({self.motion}, R = {self.radius_m:g} m)"
        lo, hi = cfg.motion.working_range_deg
        modes = loaded_frequency_table(model, s.load_kN, np.linspace(lo, hi, 31))
        return history_figures(self.to_dataframe(), meta, nodes=[p.node for p in points],
                               modes=modes)

    @property
    def min_F_A_kN(self) -> float:
        """The lowest rear-jack reaction of the run (kN); ≤ 0: the crane tips (eq. 21)."""
        return float(self.result.F_A_N.min()) / 1e3

    @property
    def tips(self) -> bool:
        return self.min_F_A_kN <= 0.0


@dataclass(frozen=True)
class SlewSimulation:
    """One slew: ``result`` (:class:`~dynamics.slew_simulate.SlewResult`, SI units)."""

    crane: Crane
    result: object

    def to_dataframe(self):
        """The table of the slew's ``history.csv`` (docs/slewing_motion.md §6), with the four
        pad forces over the slew (docs/lift_planning.md)."""
        import pandas as pd

        from .charts.outriggers import pad_history_columns

        df = self.result.to_dataframe()
        pads = pad_history_columns(self.crane.cfg, self.pad_forces_N)
        return pd.concat([df, pd.DataFrame(pads, index=df.index)], axis=1) if pads else df

    @property
    def pad_forces_N(self):
        """The four pad forces (nt, 4) over the slew, from its edge moments."""
        from .charts.outriggers import pad_history_N

        return pad_history_N(self.crane.cfg, None, edge_moments_Nm=self.result.margins_Nm)

    def plot(self) -> dict:
        """The figure ``crane-chart simulate --motion slew`` writes, by PNG file name."""
        import math as _m

        from .io.slew_figures import slew_history_figure

        r, s = self.result, self.result.settings
        meta = dict(self.crane.provenance, crane_name=self.crane.name, slew_from_deg=_m.degrees(s.slew_from_rad),
                    slew_to_deg=_m.degrees(s.slew_to_rad), slew_time_s=s.slew_time_s,
                    radius_m=s.radius_m, theta_deg=_m.degrees(r.crane.theta_rad),
                    load_kN=s.load_kN, rigid=self.crane.model.rigid)
        return {"slew.png": slew_history_figure(self.to_dataframe(), meta)}

    @property
    def min_margin_kNm(self) -> float:
        """The lowest stabilising moment about any edge over the run (kN·m); ≤ 0: it tips."""
        return float(self.result.margins_Nm.min()) / 1e3

    @property
    def tips(self) -> bool:
        return self.min_margin_kNm <= 0.0


@dataclass(frozen=True)
class LiftOff:
    """One lift-off (``crane-chart simulate --motion lift_off``): ``result`` is the
    :class:`~dynamics.lift_off.LiftOffResult`; the lift-off chart and the φ table of the crane
    at its chart radii are computed on demand."""

    crane: Crane
    result: object

    def to_dataframe(self):
        """The table of ``history.csv``: rope force, load height, F_A over time."""
        return self.result.to_dataframe()

    @property
    def dynamic_factor(self) -> float:
        return self.result.dynamic_factor

    def chart(self, radii_m=None, log=None):
        """The lift-off chart (:func:`~charts.lift_off_chart.lift_off_chart`)."""
        from .charts.lift_off_chart import lift_off_chart

        return lift_off_chart(self.crane.model, self.crane.cfg, self.result.hoist, radii_m, log=log)

    def phi_table(self, radii_m=None):
        """φ over radius and load beside EN 13001-2's φ2 (:func:`~charts.lift_off_chart.phi_table`)."""
        from .charts.lift_off_chart import phi_table

        return phi_table(self.crane.model, self.crane.cfg, self.result.hoist, radii_m)

    def plot(self, chart=None, phi=None) -> dict:
        """The figures of ``simulate --motion lift_off`` by file name (the chart figure only
        with ``chart`` and ``phi`` given)."""
        from .charts.chart import rating_basis
        from .charts.lift_off_chart import en13001_phi2
        from .io.lift_off_figures import lift_off_chart_figure, lift_off_history_figure

        r, cfg = self.result, self.crane.cfg
        meta = dict(self.crane.provenance, crane_name=cfg.name, load_kN=r.load_kN, radius_m=r.radius_m,
                    hook_speed_m_s=r.hoist.hook_speed_m_s, rigid=self.crane.model.rigid,
                    phi=r.dynamic_factor, lift_time_s=r.lift_time_s,
                    en_phi2=en13001_phi2(r.hoist.hook_speed_m_s))
        figs = {"lift_off.png": lift_off_history_figure(self.to_dataframe(), meta)}
        if chart is not None and phi is not None:
            b = rating_basis(cfg.chart)
            meta["rated_label"] = (f"rated = lifting off / {b['value']:g}" if b["rule"] == "safety_factor"
                                   else f"rated = {b['value']:g} % of lifting off")
            if b["structural_limit_kN"] is not None:
                meta["rated_label"] += f", ≤ {b['structural_limit_kN']:g} kN"
            figs["lift_off_chart.png"] = lift_off_chart_figure(chart, phi, meta)
        return figs


def station_text(point) -> str:
    """Legend text of a plotted boom point: its station name, or what it is nearest to."""
    if abs(point.node_m - point.station_m) < 0.005 and not point.station[:1].isdigit():
        return point.station
    if point.station[:1].isdigit():
        return f"nearest to {point.station_m:.2f} m"
    return f"nearest to {point.station}, {point.station_m:.2f} m"


@dataclass(frozen=True)
class Modes:
    """``boom``: per mode family the full-FE and reduced-set frequencies (Hz); ``loaded``: per
    boom angle the loaded crane's frequencies and the buckling load factor."""

    boom: object
    loaded: object

    def to_dataframe(self):
        return self.loaded


@dataclass(frozen=True)
class Chart:
    """A load chart: ``table`` (the rows of ``load_chart.csv``), the rated chart (``rated``, the
    rows of ``rated_chart.csv``) and the number of simulations it took."""

    crane: BuiltCrane
    table: object
    motion: str | None = None
    n_simulations: int = 0
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    def to_dataframe(self):
        return self.table

    @property
    def envelope(self):
        """One row per radius: the lowest tipping load of all curves and its rated load."""
        return self.table[self.table.curve == "envelope"].reset_index(drop=True)

    @property
    def rated(self):
        from .charts.chart import rated_chart

        if "rated" not in self._cache:
            cfg = self.crane.cfg
            from .charts.coverage import definition_labels

            self._cache["rated"] = rated_chart(self.table, cfg.gravity_m_s2,
                                               cfg.chart.structural_limit_kN,
                                               definition_labels(cfg))
        return self._cache["rated"]

    def plot(self, scale: str = "auto"):
        """``load_chart.png`` as a matplotlib Figure."""
        from .io.chart_files import load_chart_plot

        return load_chart_plot(self.crane.cfg, self.table, self.motion, scale)
