"""YAML crane description -> validated, typed configuration (MODEL.md, every number a config value).

The schema is a tree of pydantic models with ``extra='forbid'``: unknown keys are errors.
Cross-field checks (stations in order, wall thickness vs section, stroke vs working range, ...)
live in :func:`check_consistency` so that each message can name its key path.
"""
from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Literal, Optional

import yaml
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, PositiveInt, model_validator

BUILTIN_NAME = "coles930"


class ConfigError(Exception):
    """A problem with a crane description; ``str()`` is one line per problem, naming the key."""

    def __init__(self, problems: list[str], source: str = ""):
        self.problems = problems
        self.source = source
        prefix = f"{source}: " if source else ""
        super().__init__("\n".join(prefix + p for p in problems))


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


Point = tuple[float, float]


class Points(_Model):
    boom_foot_A0_m: Point = Field(description="boom foot pivot A0 (x, y) in m")
    cylinder_base_B0_m: Point = Field(description="lift-cylinder base pivot B0 (x, y) in m")
    jack_front_m: Point = Field(description="front (load-side) jack contact, the tipping edge")
    jack_rear_m: Point = Field(description="rear jack contact")
    chassis_cg_x_m: float = Field(description="x of the chassis + superstructure weight")
    slew_axis_x_m: float = Field(description="x of the slewing axis (radius reference)")


class Chassis(_Model):
    weight_N: PositiveFloat = Field(description="F_C, weight of chassis + superstructure")


class Station(_Model):
    name: str = ""
    s_m: float = Field(ge=0, description="distance from A0 along the boom")
    height_m: PositiveFloat = Field(description="section height h (bending plane)")
    width_m: PositiveFloat = Field(description="section width b")


class Section(_Model):
    shape: Literal["octagonal_box", "box"] = "octagonal_box"
    wall_thickness_m: PositiveFloat
    chamfer_m: float = Field(0.0, ge=0, description="45 deg chamfer leg of the outer contour")


class Modes(_Model):
    axial: int = Field(1, ge=0)
    bending_foot_span: int = Field(1, ge=0)
    bending_tip_span: int = Field(2, ge=0)


class Boom(_Model):
    length_m: PositiveFloat
    bracket_station_m: PositiveFloat
    youngs_modulus_Pa: PositiveFloat
    density_kg_m3: PositiveFloat
    section: Section
    stations: list[Station] = Field(min_length=2)
    elements_per_segment: list[PositiveInt]
    gauss_points: int = Field(4, ge=2, le=10)
    modes: Modes = Modes()
    damping_ratio: float = Field(0.02, ge=0, lt=1)
    rigid: bool = False


class Bracket(_Model):
    eye_offset_m: PositiveFloat = Field(description="AD, perpendicular to the boom, cylinder side")
    diameter_m: PositiveFloat
    density_kg_m3: PositiveFloat


class Piston(_Model):
    length_m: PositiveFloat
    outer_diameter_m: PositiveFloat
    wall_thickness_m: PositiveFloat
    density_kg_m3: PositiveFloat


class Cylinder(_Model):
    length_m: PositiveFloat
    inner_diameter_m: PositiveFloat
    outer_diameter_m: PositiveFloat
    density_kg_m3: PositiveFloat
    oil_density_kg_m3: float = Field(870.0, ge=0)


class Rope(_Model):
    initial_length_m: PositiveFloat


class Motion(_Model):
    profile: Literal["cycloidal", "trapezoidal"] = "cycloidal"
    working_range_deg: tuple[float, float]
    times_s: list[PositiveFloat] = Field(min_length=1)
    directions: list[Literal["up", "down"]] = Field(["up", "down"], min_length=1)
    ramp_s_by_time: dict[float, PositiveFloat] = {}
    ramp_fraction_of_time: float = Field(0.05, gt=0, lt=0.5)
    hook_load_kN: PositiveFloat = 32.4


class Solver(_Model):
    method: Literal["Radau", "BDF", "LSODA", "RK45", "DOP853"] = "Radau"
    rtol: float = Field(1e-5, gt=0, lt=1)
    atol: float = Field(1e-7, gt=0)
    output_step_s: PositiveFloat = 0.01
    max_drift_m: PositiveFloat = 1e-8


class Chart(_Model):
    radii_m: list[PositiveFloat] = Field(min_length=1)
    tolerance_kN: PositiveFloat = 0.1
    safety_factor: Optional[float] = Field(1.5, gt=1.0)
    stability_percent: Optional[float] = Field(None, gt=0, le=100)
    structural_limit_kN: Optional[PositiveFloat] = None
    manufacturer_kN: Optional[dict[float, PositiveFloat]] = Field(
        None, description="manufacturer's chart: radius (m) -> allowable load (kN)")


class CraneConfig(_Model):
    name: str
    gravity_m_s2: PositiveFloat = 9.81
    points: Points
    chassis: Chassis
    boom: Boom
    bracket: Bracket
    piston: Piston
    cylinder: Cylinder
    rope: Rope
    motion: Motion
    solver: Solver = Solver()
    chart: Chart

    @model_validator(mode="after")
    def _consistent(self):
        problems = check_consistency(self)
        if problems:
            raise ValueError("; ".join(problems))
        return self

    # derived quantities -------------------------------------------------------------------
    def breakpoints_m(self) -> list[float]:
        """Sorted mesh breakpoints along the boom: every station and the bracket station A."""
        pts = {round(st.s_m, 12) for st in self.boom.stations} | {round(self.boom.bracket_station_m, 12)}
        return sorted(pts)

    def ramp_s(self, motion_time_s: float) -> float:
        """Ramp length for a motion time: the table entry, else the fraction of T (MODEL.md §4)."""
        for t, r in self.motion.ramp_s_by_time.items():
            if math.isclose(t, motion_time_s, rel_tol=1e-9):
                return r
        return self.motion.ramp_fraction_of_time * motion_time_s


def check_consistency(cfg: CraneConfig) -> list[str]:
    """Cross-field checks; each message is 'key.path: value ...: what is allowed'."""
    out: list[str] = []
    b = cfg.boom
    st = b.stations
    for i in range(1, len(st)):
        if st[i].s_m <= st[i - 1].s_m:
            out.append(f"boom.stations[{i}].s_m: {st[i].s_m} must be larger than the previous "
                       f"station's {st[i - 1].s_m} (stations in order from A0)")
    if st[0].s_m != 0.0:
        out.append(f"boom.stations[0].s_m: {st[0].s_m} must be 0 (the first station is A0)")
    if abs(st[-1].s_m - b.length_m) > 1e-9:
        out.append(f"boom.stations[{len(st) - 1}].s_m: {st[-1].s_m} must equal boom.length_m = "
                   f"{b.length_m} (the last station is the tip C)")
    if not 0 < b.bracket_station_m < b.length_m:
        out.append(f"boom.bracket_station_m: {b.bracket_station_m} must lie inside the boom "
                   f"(0, {b.length_m})")
    t = b.section.wall_thickness_m
    for i, s in enumerate(st):
        if 2 * t >= min(s.height_m, s.width_m):
            out.append(f"boom.section.wall_thickness_m: {t} too large for boom.stations[{i}] "
                       f"({s.height_m} x {s.width_m}): must be below half the smaller side")
        if b.section.shape == "octagonal_box":
            c = b.section.chamfer_m
            if 2 * c >= min(s.height_m, s.width_m):
                out.append(f"boom.section.chamfer_m: {c} too large for boom.stations[{i}] "
                           f"({s.height_m} x {s.width_m}): must be below half the smaller side")
            if c - (2 - math.sqrt(2)) * t < 0:
                out.append(f"boom.section.chamfer_m: {c} too small for wall thickness {t}: the "
                           f"inner chamfer c - (2 - sqrt 2) t must not be negative")
    nseg = len(cfg.breakpoints_m()) - 1
    if len(b.elements_per_segment) != nseg:
        out.append(f"boom.elements_per_segment: {b.elements_per_segment} must list {nseg} counts, "
                   f"one per segment between {cfg.breakpoints_m()} (stations and A)")
    if not b.rigid and b.modes.axial + b.modes.bending_foot_span + b.modes.bending_tip_span == 0:
        out.append("boom.modes: 0 modes in all; a flexible boom needs at least one "
                   "(or set boom.rigid: true)")
    p = cfg.points
    if not p.jack_rear_m[0] < p.jack_front_m[0]:
        out.append(f"points.jack_rear_m: x = {p.jack_rear_m[0]} must be behind (less than) "
                   f"points.jack_front_m x = {p.jack_front_m[0]}")
    if cfg.piston.wall_thickness_m * 2 >= cfg.piston.outer_diameter_m:
        out.append(f"piston.wall_thickness_m: {cfg.piston.wall_thickness_m} must be below half "
                   f"the outer diameter {cfg.piston.outer_diameter_m}")
    if cfg.cylinder.inner_diameter_m >= cfg.cylinder.outer_diameter_m:
        out.append(f"cylinder.inner_diameter_m: {cfg.cylinder.inner_diameter_m} must be smaller "
                   f"than cylinder.outer_diameter_m {cfg.cylinder.outer_diameter_m}")
    lo, hi = cfg.motion.working_range_deg
    if not (-90 < lo < hi < 90):
        out.append(f"motion.working_range_deg: [{lo}, {hi}] must be increasing within (-90, 90)")
    else:
        from .kinematics import CraneGeometry  # local: geometry needs a valid config

        g = CraneGeometry.from_config(cfg)
        for ang in (lo, hi):
            head = g.piston_head_position_m(math.radians(ang))
            if head < 0:
                out.append(f"motion.working_range_deg: {ang} puts the piston head {head:.3f} m "
                           f"behind B0 (the cylinder cannot retract that far)")
            elif head > cfg.cylinder.length_m:
                out.append(f"motion.working_range_deg: {ang} puts the piston head {head:.3f} m "
                           f"from B0, past the cylinder length {cfg.cylinder.length_m} m")
        for i, r in enumerate(cfg.chart.radii_m):
            r_lo, r_hi = g.radius_m(math.radians(hi)), g.radius_m(math.radians(lo))
            if not r_lo <= r <= r_hi:
                out.append(f"chart.radii_m[{i}]: {r} outside the working range's radii "
                           f"[{r_lo:.3f}, {r_hi:.3f}] m")
            elif r + p.slew_axis_x_m <= p.jack_front_m[0]:
                out.append(f"chart.radii_m[{i}]: {r} puts the tip inside the tipping edge "
                           f"(x = {r + p.slew_axis_x_m:.3f} <= jack_front x {p.jack_front_m[0]})")
    for t_s in cfg.motion.times_s:
        if 2 * cfg.ramp_s(t_s) >= t_s:
            out.append(f"motion.times_s: {t_s} is not longer than its two ramps of "
                       f"{cfg.ramp_s(t_s)} s")
    return out


def _format_pydantic_error(err) -> list[str]:
    out = []
    for e in err.errors():
        loc = ""
        for part in e.get("loc", ()):
            loc += f"[{part}]" if isinstance(part, int) else (("." if loc else "") + str(part))
        msg = e.get("msg", "")
        if msg.startswith("Value error, "):
            # consistency problems already carry their key paths
            out.extend(m.strip() for m in msg[len("Value error, "):].split("; "))
            continue
        val = e.get("input")
        if e.get("type") == "missing":
            out.append(f"{loc}: missing (required key)")
        elif e.get("type") == "extra_forbidden":
            out.append(f"{loc}: unknown key")
        else:
            out.append(f"{loc}: {val!r}: {msg}")
    return out


def parse_config(data: dict, source: str = "") -> CraneConfig:
    """Validate a mapping into a :class:`CraneConfig`, raising :class:`ConfigError`."""
    from pydantic import ValidationError

    if not isinstance(data, dict):
        raise ConfigError([f"top level: expected a mapping of keys, got {type(data).__name__}"], source)
    try:
        return CraneConfig.model_validate(data)
    except ValidationError as err:
        raise ConfigError(_format_pydantic_error(err), source) from None


def read_yaml(path: Path | str | None) -> tuple[dict, str]:
    """The raw mapping of a config file (or of the built-in COLES 930 when ``path`` is None)."""
    if path is None:
        text = resources.files("flexcrane_cli.data").joinpath(f"{BUILTIN_NAME}.yaml").read_text()
        source = f"<built-in {BUILTIN_NAME}>"
    else:
        path = Path(path)
        source = str(path)
        try:
            text = path.read_text()
        except OSError as exc:
            raise ConfigError([f"cannot read the config file: {exc.strerror}"], source) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError([f"YAML syntax error at {where}{problem}"], source) from None
    return data, source


def load_config(path: Path | str | None = None) -> CraneConfig:
    """Load and validate a crane description; ``None`` gives the built-in COLES 930."""
    data, source = read_yaml(path)
    return parse_config(data, source)


def config_name(path: Path | str | None) -> str:
    return BUILTIN_NAME if path is None else Path(path).stem
