"""The Python front door (docs/api.md): a crane loaded once, then simulated, charted and analysed
from a notebook with the same functions the command line uses.

    >>> import flexcrane_cli as fc
    >>> crane = fc.load_crane("configs/coles930.yaml")
    >>> run = crane.simulate(time_s=10, load_kN=32.4)
    >>> run.to_dataframe()[["t_s", "theta_deg", "F_A_N"]]

:func:`load_crane` runs every check of ``crane-chart validate`` (the description, then the
crane's statics: it stands unloaded, its output grids fit); bad arguments raise
:class:`ConfigError` naming the argument, numerical failures :class:`SimulationError`. The
command line (:mod:`.cli`) calls :func:`run_settings` with its option names, so that both
explain a bad value the same way.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from .charts.plan import BuiltCrane
from .config.messages import ConfigError
from .dynamics.simulate import SimulationError

__all__ = ["Chart", "ConfigError", "Crane", "Modes", "Simulation", "SimulationError",
           "load_crane", "run_settings"]

#: The argument names of :meth:`Crane.simulate`, as messages name them.
ARGUMENTS = dict(time="time_s", load="load_kN", direction="direction", ramp="ramp_s",
                 profile="profile", motion="motion", radius="radius_m")


def load_crane(path: str | Path | None = None, *, rigid: bool = False) -> "Crane":
    """The crane of a YAML description (None: the built-in COLES 930), checked as
    ``crane-chart validate`` checks it; ``rigid``: every run with a rigid boom."""
    from .config.reading import load_config

    return Crane.from_config(load_config(path), rigid=rigid, source=path)


def _bad(names: dict, arg: str, value, allowed: str):
    raise ConfigError([f"{names.get(arg, arg)}: {value!r}: {allowed}"])


def _plausible(names: dict, arg: str, value: float, config_key: str) -> None:
    """An argument overriding a config value obeys the same plausibility bounds."""
    from .config.values import PLAUSIBLE

    lo, hi = PLAUSIBLE[config_key]
    if not lo <= value <= hi:
        _bad(names, arg, value, f"outside the plausible range {lo:g} .. {hi:g} of {config_key} "
                                f"(README, plausibility bounds)")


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


@dataclass(frozen=True)
class Crane:
    """One crane, loaded and checked once: its description ``cfg`` and its model ``model`` (the
    one every run uses: rigid if the config's boom is, or if loaded with ``rigid=True``)."""

    built: BuiltCrane
    source: str | Path | None = None

    @classmethod
    def from_config(cls, cfg, rigid: bool = False, source=None) -> "Crane":
        """The crane of a validated config, after the checks that need its model (it stands
        unloaded over the working range; the footprint's weights): ConfigError otherwise."""
        from .charts.preflight import footprint_problems, unloaded_stability_problems

        built = BuiltCrane.build(cfg, rigid)
        problems = unloaded_stability_problems(cfg, built.run_model)
        if not problems:
            problems = footprint_problems(cfg)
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

    def simulate(self, time_s: float = 10.0, load_kN: float | None = None, direction: str = "up",
                 *, motion: str = "full", radius_m: float | None = None,
                 ramp_s: float | None = None, profile: str | None = None) -> "Simulation":
        """One luffing motion (docs/model.md §4): the full working range up or down in
        ``time_s`` seconds, or an operator ``motion`` (from_radius, to_radius, lmi_stop) at
        ``radius_m`` (docs/operator_motions.md). Defaults: the config's hook load, ramp rule
        and profile."""
        from .dynamics.simulate import simulate

        settings = run_settings(self, time_s, load_kN, direction, ramp_s, profile, motion,
                                radius_m)
        return Simulation(self, simulate(self.model, settings), motion, radius_m)

    def modes(self, load_kN: float | None = None, angles_deg=None) -> "Modes":
        """Natural frequencies of the boom alone (full FE vs the reduced set) and of the loaded
        crane at rest over the boom angle, with the boom's buckling load factor (as
        ``crane-chart modes``); default: 31 angles over the working range."""
        import numpy as np

        from .dynamics.modal import boom_frequency_table, loaded_frequency_table

        load_kN = self.cfg.motion.hook_load_kN if load_kN is None else load_kN
        if not math.isfinite(load_kN) or load_kN <= 0:
            _bad(ARGUMENTS, "load", load_kN, "the hook load must be a positive number of kN")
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

        if motion is not None:
            check_motion_kind(motion)
        cfg = with_overrides(self.cfg, times_s, directions, radii_m, tolerance_kN)
        built = BuiltCrane(cfg, self.built.model, self.built.rigid)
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

    def to_dataframe(self):
        """The table of ``history.csv`` (one row per output step; README, history columns)."""
        from .dynamics.response import history_table

        return history_table(self.result, self.crane.model)

    def plot(self) -> dict:
        """The figures ``crane-chart simulate`` writes, by PNG file name (matplotlib Figures)."""
        import numpy as np

        from .dynamics.modal import loaded_frequency_table
        from .geometry.stations import boom_points
        from .io.figures import history_figures

        cfg, model, s = self.crane.cfg, self.crane.model, self.result.settings
        points = boom_points(cfg.plots.stations, cfg.station_names_m(), model.boom.fe.s_nodes)
        meta = dict(load_kN=s.load_kN, motion_time_s=s.motion_time_s, direction=s.direction,
                    crane_name=cfg.name, rigid=model.rigid,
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
