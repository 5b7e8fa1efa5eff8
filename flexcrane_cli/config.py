"""YAML crane description -> validated, typed configuration (docs/model.md §9: every number
a config value).

The schema is a tree of pydantic models with ``extra='forbid'``: unknown keys are errors.
Every wrong input is reported as ONE line per problem, ``key.path: value: what is allowed``
(for example ``boom.stations[2].width_m: -0.3: must be > 0 (m)``); pydantic's own wording is
never shown. Scalars are validated by the small converters below (numbers must be finite,
booleans must be true/false, a number written with a unit gets a hint in the key's unit).
Cross-field checks (stations in order, wall thickness vs section, mesh, stroke vs working
range, ...) are the ``_check_*`` functions, run as model validators of the smallest model
holding all the fields involved, so that each message can name its key path.
"""
from __future__ import annotations

import math
import re
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal, Optional, Union

import annotated_types as at
import yaml
from pydantic import (BaseModel, BeforeValidator, ConfigDict, Field, ValidationError,
                      model_validator)
from pydantic_core import PydanticCustomError

from .boom_points import DEFAULT_STATIONS, named_stations_m

BUILTIN_NAME = "coles930"

#: Tolerance (m) for "equal" stations along the boom (last station = tip, node lists).
STATION_TOL_M = 1e-9
#: Upper limit of the total number of boom elements (the FE matrices are dense).
MAX_ELEMENTS = 1000
#: Whole numbers (counts) beyond this are typos, not meshes.
MAX_COUNT = 10**9
#: A crane description larger than this is refused before it is read (README "Limits").
MAX_CONFIG_BYTES = 1 << 20
#: Output steps of one run allowed by solver.output_step_s (simulate.MAX_OUTPUT_STEPS is the
#: bound of the refined grid, checked with the model).
MAX_OUTPUT_STEPS = 200_000

#: Physical plausibility bounds (inclusive, in the key's unit): a value outside cannot
#: describe a mobile crane (5 t .. 100 t cranes use about a tenth to a hundredth of each
#: range). Documented in the README, "Plausibility bounds". ``[]`` = every list item.
PLAUSIBLE = {
    "gravity_m_s2": (0.1, 100.0),
    "chassis.weight_N": (1e3, 1e9),
    "boom.length_m": (0.5, 500.0),
    "boom.youngs_modulus_Pa": (1e8, 1e13),
    "boom.density_kg_m3": (100.0, 1e5),
    "boom.section.wall_thickness_m": (1e-4, 1.0),
    "boom.stations[].height_m": (1e-3, 50.0),
    "boom.stations[].width_m": (1e-3, 50.0),
    "bracket.eye_offset_m": (1e-3, 100.0),
    "bracket.diameter_m": (1e-4, 10.0),
    "bracket.density_kg_m3": (100.0, 1e5),
    "piston.length_m": (1e-2, 500.0),
    "piston.outer_diameter_m": (1e-3, 10.0),
    "piston.wall_thickness_m": (1e-4, 5.0),
    "piston.density_kg_m3": (100.0, 1e5),
    "cylinder.length_m": (1e-2, 500.0),
    "cylinder.inner_diameter_m": (1e-3, 10.0),
    "cylinder.outer_diameter_m": (1e-3, 10.0),
    "cylinder.density_kg_m3": (100.0, 1e5),
    "cylinder.oil_density_kg_m3": (0.0, 1e5),
    "rope.initial_length_m": (1e-3, 2000.0),
    "motion.times_s[]": (1e-3, 1e4),
    "motion.hook_load_kN": (1e-3, 1e6),
    "chart.structural_limit_kN": (1e-3, 1e6),
}


class ConfigError(Exception):
    """A problem with a crane description; ``str()`` is one line per problem, naming the key."""

    def __init__(self, problems: list[str], source: str = ""):
        self.problems = problems
        self.source = source
        prefix = f"{source}: " if source else ""
        super().__init__("\n".join(prefix + p for p in problems))


# --------------------------------------------------------------------------------------------
# scalar converters: raise PydanticCustomError with our own types; the wording (with the key's
# unit) is made by the error formatter below, which knows the key path.
# --------------------------------------------------------------------------------------------
class _Kind:
    """Marker in ``Annotated`` metadata: what kind of value a field holds (for messages)."""

    def __init__(self, kind: str):
        self.kind = kind

    def __repr__(self) -> str:  # pragma: no cover - debugging aid
        return f"_Kind({self.kind!r})"


_NUM = r"[+-]?(?:\d[\d_]*\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_NUM_RE = re.compile(rf"^\s*{_NUM}\s*$")
_NUM_UNIT_RE = re.compile(rf"^\s*({_NUM})\s*([A-Za-z%\u00b0\u00b5].*?)\s*$")
_DECIMAL_COMMA_RE = re.compile(r"^\s*[+-]?\d+,\d+\s*$")


def _finite(x: float, v) -> float:
    if not math.isfinite(x):
        raise PydanticCustomError("cfg_not_finite", "not a finite number")
    return x


def _to_number(v):
    """A finite float. Numeric strings are accepted: PyYAML reads ``2e11`` (no dot) as text."""
    if isinstance(v, bool):
        raise PydanticCustomError("cfg_not_number", "not a number")
    if isinstance(v, int):
        try:
            return float(v)
        except OverflowError:
            raise PydanticCustomError("cfg_too_large", "number too large") from None
    if isinstance(v, float):
        return _finite(v, v)
    if isinstance(v, str):
        if _DECIMAL_COMMA_RE.match(v):
            pass  # the formatter suggests the decimal point
        elif _NUM_RE.match(v):
            try:
                return _finite(float(v.strip()), v)
            except ValueError:
                pass
        elif v.strip().lower().lstrip("+-.") in ("nan", "inf", "infinity"):
            raise PydanticCustomError("cfg_not_finite", "not a finite number")
        else:
            m = _NUM_UNIT_RE.match(v)
            if m and not re.match(r"[xXbBoO]\d", m.group(2)):  # 0x10 is no unit
                raise PydanticCustomError("cfg_number_with_unit", "number with a unit",
                                          {"number": m.group(1), "unit": m.group(2)})
    raise PydanticCustomError("cfg_not_number", "not a number")


def _to_int(v):
    """A whole number (an integral float such as 2.0 is accepted)."""
    if isinstance(v, bool):
        raise PydanticCustomError("cfg_not_int", "not a whole number")
    if isinstance(v, float) and math.isfinite(v) and v.is_integer():
        v = int(v)
    if isinstance(v, int):
        if abs(v) > MAX_COUNT:
            raise PydanticCustomError("cfg_too_large", "number too large")
        return v
    raise PydanticCustomError("cfg_not_int", "not a whole number")


def _to_bool(v):
    if isinstance(v, bool):
        return v
    raise PydanticCustomError("cfg_not_bool", "not true or false")


def _to_text(v):
    if isinstance(v, str):
        return v
    raise PydanticCustomError("cfg_not_text", "not text")


def _to_pair(v):
    if isinstance(v, (list, tuple)) and len(v) == 2:
        return tuple(v)
    raise PydanticCustomError("cfg_not_pair", "not a pair")


def _choice(*choices: str):
    def check(v):
        if isinstance(v, str) and v in choices:
            return v
        raise PydanticCustomError("cfg_choice", "not one of the choices", {"choices": choices})

    return Annotated[Literal[choices], BeforeValidator(check), _Kind("choice")]


Number = Annotated[float, BeforeValidator(_to_number), _Kind("number")]
Positive = Annotated[Number, at.Gt(0)]
NonNegative = Annotated[Number, at.Ge(0)]
Count = Annotated[int, BeforeValidator(_to_int), _Kind("int")]
PositiveCount = Annotated[Count, at.Ge(1)]
Flag = Annotated[bool, BeforeValidator(_to_bool), _Kind("bool")]
Text = Annotated[str, BeforeValidator(_to_text), _Kind("text")]
Point = Annotated[tuple[Number, Number], BeforeValidator(_to_pair), _Kind("pair")]


def _raise_problems(check, obj, where: str):
    """Run a consistency check inside a model validator; problems -> one pydantic error."""
    try:
        problems = check(obj)
    except Exception as exc:  # a check must never crash the validation (no traceback)
        problems = [f"{where}: could not be checked ({type(exc).__name__}: "
                    f"{_one_line(str(exc))})"]
    if problems:
        raise PydanticCustomError("cfg_consistency", "{problems}", {"problems": "\n".join(problems)})


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, defer_build=True)


class Points(_Model):
    boom_foot_A0_m: Point = Field(description="boom foot pivot A0 (x, y) in m")
    cylinder_base_B0_m: Point = Field(description="lift-cylinder base pivot B0 (x, y) in m")
    jack_front_m: Point = Field(description="front (load-side) jack contact, the tipping edge")
    jack_rear_m: Point = Field(description="rear jack contact")
    chassis_cg_x_m: Number = Field(description="x of the chassis + superstructure weight")
    slew_axis_x_m: Number = Field(description="x of the slewing axis (radius reference)")

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_points, self, "points")
        return self


class Chassis(_Model):
    weight_N: Positive = Field(description="F_C, weight of chassis + superstructure")
    counterweight_N: NonNegative = Field(0.0, description="extra counterweight on the "
                                         "superstructure (turns with it); adds to F_C")
    counterweight_x_m: Optional[Number] = Field(None, description="x of the counterweight's "
                                                "centre in the boom plane (at slew angle 0)")


class Footprint(_Model):
    """Outrigger footprint in plan and the slewing weight split (README "Slewing sectors").

    Plan coordinates: x as in ``points`` (the boom plane at slew angle 0), y lateral (to the
    left); the jack contacts lie at the height of ``points.jack_front_m``."""

    jack_front_right_m: Point = Field(description="front right jack contact (x, y) in plan")
    jack_front_left_m: Point = Field(description="front left jack contact (x, y) in plan")
    jack_rear_left_m: Point = Field(description="rear left jack contact (x, y) in plan")
    jack_rear_right_m: Point = Field(description="rear right jack contact (x, y) in plan")
    slew_axis_y_m: Number = Field(0.0, description="y of the slew axis in plan (x: points.slew_axis_x_m)")
    superstructure_weight_N: Positive = Field(description="part of chassis.weight_N that turns "
                                              "with the slew angle (without the counterweight)")
    superstructure_cg_x_m: Number = Field(description="x of its centre in the boom plane (at slew angle 0)")
    carrier_cg_y_m: Number = Field(0.0, description="y of the carrier's centre in plan (its x "
                                   "follows from chassis.weight_N at points.chassis_cg_x_m)")


class Station(_Model):
    name: Text = ""
    s_m: NonNegative = Field(description="distance from A0 along the boom")
    height_m: Positive = Field(description="section height h (bending plane)")
    width_m: Positive = Field(description="section width b")


class Section(_Model):
    shape: _choice("octagonal_box", "box") = Field(
        description="hollow section: octagonal_box (h x b box with 45 deg chamfers) or box")
    wall_thickness_m: Positive = Field(description="constant wall thickness t (m)")
    chamfer_m: NonNegative = Field(description="45 deg chamfer leg c of the outer contour (m); "
                                               "0 for shape box")


class Modes(_Model):
    axial: Count = Field(ge=0, description="axial fixed-interface modes (A0 fixed)")
    bending_foot_span: Count = Field(ge=0,
                                    description="bending modes of A0-A (A0 hinged, A clamped)")
    bending_tip_span: Count = Field(ge=0, description="bending modes of A-C (A clamped, C free)")
    tip_force_correction: Flag = Field(
        True, description="second_order only: add the static correction mode of the tip force")


class Boom(_Model):
    length_m: Positive
    bracket_station_m: Positive
    youngs_modulus_Pa: Positive
    density_kg_m3: Positive
    section: Section
    stations: list[Station] = Field(min_length=2)
    elements_per_segment: Optional[list[PositiveCount]] = Field(
        None, description="elements per segment between the breakpoints (stations and A)")
    node_stations_m: Optional[list[NonNegative]] = Field(
        None, description="explicit node list (alternative to elements_per_segment): "
                          "0, A, every station and the tip, strictly increasing")
    gauss_points: Count = Field(4, ge=2, le=10)
    modes: Modes = Field(description="number of fixed-interface modes per family")
    damping_ratio: Number = Field(ge=0, lt=1, description="Rayleigh damping ratio at the two "
                                                          "lowest frequencies of the boom alone")
    rigid: Flag = False
    theory: _choice("linear", "second_order") = Field(
        "second_order", description="linear: the paper's small-deflection boom; second_order: "
                                    "geometric stiffness and foreshortening kinematics")

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_boom, self, "boom")
        return self

    def breakpoints_m(self) -> list[float]:
        """Sorted mesh breakpoints along the boom: every station and the bracket station A."""
        pts = {round(st.s_m, 12) for st in self.stations} | {round(self.bracket_station_m, 12)}
        return sorted(pts)

    def mesh_nodes_m(self) -> list[float]:
        """Node stations of the FE mesh (the explicit list, or equal elements per segment)."""
        if self.node_stations_m is not None:
            return list(self.node_stations_m)
        bp = self.breakpoints_m()
        s = [bp[0]]
        for a, b, n in zip(bp[:-1], bp[1:], self.elements_per_segment or ()):
            s.extend(a + (b - a) * k / n for k in range(1, n + 1))
        return s


class Bracket(_Model):
    eye_side: _choice("below", "above") = Field(
        description="side of the boom chord A0-A on which the rod eye D lies (the cylinder side)")
    eye_offset_m: Positive = Field(description="AD: distance of the rod eye D from the boom "
                                               "chord, perpendicular to it (m)")
    eye_along_m: Number = Field(description="offset of D along the chord from the bracket "
                                            "station A, positive towards the tip (m); 0: AD "
                                            "perpendicular to the boom")
    diameter_m: Positive
    density_kg_m3: Positive


class Piston(_Model):
    length_m: Positive
    outer_diameter_m: Positive
    wall_thickness_m: Positive
    density_kg_m3: Positive

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_piston, self, "piston")
        return self


class Cylinder(_Model):
    length_m: Positive
    inner_diameter_m: Positive
    outer_diameter_m: Positive
    density_kg_m3: Positive
    oil_density_kg_m3: NonNegative = Field(description="oil column density (kg/m3); 0: no oil mass")

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_cylinder, self, "cylinder")
        return self


class Rope(_Model):
    initial_length_m: Positive


class Motion(_Model):
    profile: _choice("cycloidal", "trapezoidal") = Field(
        description="piston speed profile in the ramps: cycloidal (paper eq. 20) or trapezoidal")
    working_range_deg: Annotated[Point, _Kind("range")]
    times_s: list[Positive] = Field(min_length=1)
    directions: list[_choice("up", "down")] = Field(["up", "down"], min_length=1)
    ramp_s_by_time: dict[Positive, Positive] = Field(
        {}, description="ramp length (s) by motion time T (s); other T use ramp_fraction_of_time")
    ramp_fraction_of_time: Number = Field(gt=0, lt=0.5, description="ramp length as a fraction "
                                          "of the motion time T, for T not in ramp_s_by_time")
    hook_load_kN: Positive = Field(description="hook load of a single simulate/modes run (kN)")

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_motion, self, "motion")
        return self

    def ramp_s(self, motion_time_s: float) -> float:
        """Ramp length for T: the table entry, else a fraction of T (docs/model.md §4)."""
        t = self.ramp_table_time(motion_time_s)
        if t is not None:
            return self.ramp_s_by_time[t]
        return self.ramp_fraction_of_time * motion_time_s

    def ramp_table_time(self, motion_time_s: float) -> float | None:
        """The key of ``ramp_s_by_time`` that matches a motion time, or None."""
        for t in self.ramp_s_by_time:
            if math.isclose(t, motion_time_s, rel_tol=1e-9):
                return t
        return None


class Solver(_Model):
    method: _choice("Radau", "BDF", "LSODA", "RK45", "DOP853") = "Radau"
    engine: _choice("compiled", "scipy") = "compiled"
    rtol: Number = Field(1e-5, gt=0, lt=1)
    atol: Number = Field(1e-7, gt=0)
    output_step_s: Positive = 0.01
    max_drift_m: Positive = 1e-8


class Validity(_Model):
    """Limits of the paper's model (rigid rope in tension, small swing, small deflections)."""

    max_swing_deg: Positive = 10.0
    max_tip_deflection_fraction: Positive = Field(0.02, lt=1)
    max_buckling_ratio: Positive = Field(0.3, lt=1, description="axial force state / critical (1/λ_cr)")


class Chart(_Model):
    radii_m: list[Positive] = Field(
        min_length=1, description="chart radii R (m), slew axis to the undeformed tip")
    tolerance_kN: Positive = Field(
        description="final bracket width of each dynamic tipping load (kN)")
    scan_factors_of_rigid: list[Positive] = Field(
        [0.97, 1.03], min_length=1,
        description="first scan of the flexible search: loads = these factors x the first guess "
                    "(the rigid chart x the static sag ratio)")
    fragility_fraction_of_load: Number = Field(
        0.05, gt=0, lt=1, description="the fragility band reports the loads at which the lowest "
                                      "jack reaction is +/- this fraction of the load's weight")
    check_relative_tolerance: Number = Field(
        0.005, gt=0, lt=1, description="--check: allowed difference max(2 x tolerance_kN, this "
                                       "fraction x the stored load)")
    safety_factor: Optional[Number] = Field(
        None, gt=1.0, description="rating basis (give this or stability_percent): rated load = "
                                  "tipping load / safety_factor")
    stability_percent: Optional[Number] = Field(
        None, gt=0, le=100, description="rating basis (give this or safety_factor): rated load = "
                                        "tipping load x stability_percent / 100")
    structural_limit_kN: Optional[Positive] = Field(
        None, description="cap of every rated load (the crane's structural rating), kN")
    manufacturer_kN: Optional[dict[Positive, Positive]] = Field(
        None, description="manufacturer's chart: radius (m) -> allowable load (kN), drawn beside "
                          "the results and compared in load_chart.csv")

    @model_validator(mode="after")
    def _single_rating_basis(self):
        _raise_problems(_check_rating_basis, self, "chart")
        return self


def _to_station(v):
    """A plotted station: a distance from A0 in m, or a station name (checked against the boom)."""
    if isinstance(v, str) and v.strip():
        return v.strip()
    if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
        return float(v)
    raise PydanticCustomError("cfg_station", "expected a distance from A0 in m or a station name")


PlotStation = Annotated[Union[float, str], BeforeValidator(_to_station), _Kind("station")]


class Plots(_Model):
    """What `simulate` plots (README, "Plotted boom points")."""

    stations: list[PlotStation] = Field(
        default_factory=lambda: list(DEFAULT_STATIONS), min_length=1,
        description="boom points whose deflections are plotted: distances from A0 in m or names "
                    "(boom.stations names, A, foot_span_mid, tip_span_mid, mid, tip); each is "
                    "shown at the nearest mesh node")


class OperatorMotions(_Model):
    """Operator motions beside the paper's full-range one (docs/operator_motions.md)."""

    lmi_stop_ramp_s: Positive = Field(0.3, description="lmi_stop: deceleration ramp of the LMI "
                                                       "cut-off (emergency stop), s")
    dwell_s: NonNegative = Field(5.0, description="to_radius, lmi_stop: time simulated at rest "
                                                  "after the stop (load swing, boom ringing), s")


class SafeLuffing(_Model):
    """Search of the shortest safe motion time (docs/safe_luffing.md)."""

    margin_kN: NonNegative = Field(0.0, description="required rear-jack reaction: F_A >= margin")
    ramp_s: Positive = Field(1.0, description="ramp length of every motion time searched "
                                              "(valve opening time), s")
    shortest_time_s: Positive = Field(4.0, description="fastest full-range motion considered, s")
    longest_time_s: Positive = Field(300.0, description="slowest full-range motion considered, s")
    scan_points: PositiveCount = Field(7, description="geometric scan of motion times (at least 3)")
    time_tolerance_fraction: Positive = Field(0.02, lt=0.5, description="bracket on T, relative")

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_safe_luffing, self, "safe_luffing")
        return self


def _check_safe_luffing(sl: "SafeLuffing") -> list[str]:
    out = []
    if not sl.shortest_time_s > 2 * sl.ramp_s:
        out.append(f"safe_luffing.shortest_time_s: {_g(sl.shortest_time_s)}: must be longer "
                   f"than its two ramps of safe_luffing.ramp_s = {_g(sl.ramp_s)} s")
    if sl.scan_points < 3:
        out.append(f"safe_luffing.scan_points: {sl.scan_points}: must be at least 3")
    if not sl.longest_time_s > sl.shortest_time_s:
        out.append(f"safe_luffing.longest_time_s: {_g(sl.longest_time_s)}: must be longer "
                   f"than safe_luffing.shortest_time_s = {_g(sl.shortest_time_s)} s")
    return out


class CraneConfig(_Model):
    name: Text
    gravity_m_s2: Positive = 9.81
    points: Points
    chassis: Chassis
    boom: Boom
    bracket: Bracket
    piston: Piston
    cylinder: Cylinder
    rope: Rope
    motion: Motion
    solver: Solver = Solver()
    validity: Validity = Validity()
    chart: Chart
    plots: Plots = Plots()
    operator_motions: OperatorMotions = OperatorMotions()
    safe_luffing: SafeLuffing = SafeLuffing()
    footprint: Optional[Footprint] = None

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_crane, self, "config")
        return self

    @model_validator(mode="after")
    def _plots_consistent(self):
        _raise_problems(_check_plots, self, "plots")
        return self

    def station_names_m(self) -> dict[str, float]:
        """Every station name a plotted point may use -> s in m (:mod:`boom_points`)."""
        b = self.boom
        return named_stations_m(b.length_m, b.bracket_station_m,
                                [(st.name, st.s_m) for st in b.stations])

    # derived quantities -------------------------------------------------------------------
    def breakpoints_m(self) -> list[float]:
        """Sorted mesh breakpoints along the boom: every station and the bracket station A."""
        return self.boom.breakpoints_m()

    def ramp_s(self, motion_time_s: float) -> float:
        """Ramp length for T: the table entry, else a fraction of T (docs/model.md §4)."""
        return self.motion.ramp_s(motion_time_s)


# --------------------------------------------------------------------------------------------
# consistency checks: each message is 'key.path: value: what is allowed'
# --------------------------------------------------------------------------------------------
def _g(x) -> str:
    """A number for a message: exact for given values, short for derived ones."""
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x) if abs(x) < 10**30 else f"{str(x)[:12]}...({len(str(abs(x)))} digits)"
    if isinstance(x, float):
        if math.isnan(x):
            return ".nan"
        if math.isinf(x):
            return ".inf" if x > 0 else "-.inf"
        return f"{x:.12g}"
    return str(x)


def _d(x: float) -> str:
    """A derived number, 4 significant digits."""
    return f"{x:.4g}"


def _check_points(p: Points) -> list[str]:
    out = []
    rear, front = p.jack_rear_m[0], p.jack_front_m[0]
    if not rear < front:
        out.append(f"points.jack_rear_m: x = {_g(rear)}: must be behind (less than) the front "
                   f"jack, points.jack_front_m x = {_g(front)}")
    elif not rear < p.chassis_cg_x_m < front:
        out.append(f"points.chassis_cg_x_m: {_g(p.chassis_cg_x_m)}: must lie between the jacks, "
                   f"points.jack_rear_m x = {_g(rear)} and points.jack_front_m x = {_g(front)}")
    return out


def _check_piston(p: Piston) -> list[str]:
    if 2 * p.wall_thickness_m >= p.outer_diameter_m:
        return [f"piston.wall_thickness_m: {_g(p.wall_thickness_m)}: must be less than half the "
                f"outer diameter piston.outer_diameter_m = {_g(p.outer_diameter_m)} m"]
    return []


def _check_cylinder(c: Cylinder) -> list[str]:
    if c.inner_diameter_m >= c.outer_diameter_m:
        return [f"cylinder.inner_diameter_m: {_g(c.inner_diameter_m)}: must be less than "
                f"cylinder.outer_diameter_m = {_g(c.outer_diameter_m)} m"]
    return []


def _check_boom(b: Boom) -> list[str]:
    out: list[str] = []
    st, L = b.stations, b.length_m
    n = len(st)
    # stations: 0 = A0, increasing, inside the boom, the last one at the tip
    if st[0].s_m != 0.0:
        out.append(f"boom.stations[0].s_m: {_g(st[0].s_m)}: must be 0 (the first station is the "
                   f"boom foot A0)")
    flagged = False  # the previous station was reported already: do not compare against it
    for i in range(1, n):
        s, prev = st[i].s_m, st[i - 1].s_m
        n_before = len(out)
        if i == n - 1 and abs(s - L) > STATION_TOL_M:
            out.append(f"boom.stations[{i}].s_m: {_g(s)}: must equal boom.length_m = {_g(L)} "
                       f"(the last station is the tip C)")
        elif i < n - 1 and s > L:
            out.append(f"boom.stations[{i}].s_m: {_g(s)}: outside the boom; stations lie within "
                       f"[0, boom.length_m = {_g(L)}]")
        elif s <= prev and not flagged:
            out.append(f"boom.stations[{i}].s_m: {_g(s)}: must be larger than the previous "
                       f"station's boom.stations[{i - 1}].s_m = {_g(prev)} (stations in order "
                       f"from A0 to the tip)")
        flagged = len(out) > n_before
    if not b.bracket_station_m < L:
        out.append(f"boom.bracket_station_m: {_g(b.bracket_station_m)}: must lie inside the boom, "
                   f"between 0 and boom.length_m = {_g(L)}")
    stations_ok = not out  # the mesh checks below need valid stations and A
    # section: the wall and the chamfer must fit the smallest station
    t = b.section.wall_thickness_m
    i_min = min(range(n), key=lambda k: min(st[k].height_m, st[k].width_m))
    h, w = st[i_min].height_m, st[i_min].width_m
    side = min(h, w)
    where = f"the section at boom.stations[{i_min}] ({_g(h)} x {_g(w)} m)"
    if 2 * t >= side:
        out.append(f"boom.section.wall_thickness_m: {_g(t)}: too large for {where}; must be less "
                   f"than half the smaller side, {_g(side / 2)} m")
    elif b.section.shape == "octagonal_box":
        c = b.section.chamfer_m
        c_max = side / 2 - (math.sqrt(2) - 1) * t
        if c >= c_max:
            out.append(f"boom.section.chamfer_m: {_g(c)}: too large for {where} with wall "
                       f"{_g(t)} m; must be less than {_d(c_max)} m (half the smaller side minus "
                       f"(sqrt 2 - 1) x wall thickness)")
        elif c - (2 - math.sqrt(2)) * t < 0:
            out.append(f"boom.section.chamfer_m: {_g(c)}: too small for the wall thickness "
                       f"{_g(t)} m; must be at least (2 - sqrt 2) x boom.section.wall_thickness_m "
                       f"= {_d((2 - math.sqrt(2)) * t)} m (the inner chamfer must not be negative)")
    # mesh: elements per segment XOR an explicit node list
    eps, nodes = b.elements_per_segment, b.node_stations_m
    mesh_ok = False
    if eps is not None and nodes is not None:
        out.append(f"boom.node_stations_m: {_show(nodes)}: give either boom.elements_per_segment "
                   f"or boom.node_stations_m, not both")
    elif eps is None and nodes is None:
        out.append("boom.elements_per_segment: missing required key; expected a list of whole "
                   "numbers >= 1, one per segment (or give boom.node_stations_m, an explicit "
                   "node list)")
    elif not stations_ok:
        pass
    elif eps is not None:
        bp = b.breakpoints_m()
        nseg = len(bp) - 1
        if len(eps) != nseg:
            out.append(f"boom.elements_per_segment: {_show(eps)}: must list {nseg} counts, one per "
                       f"segment between the breakpoints {_show(bp)} (stations and A)")
        elif sum(eps) > MAX_ELEMENTS:
            out.append(f"boom.elements_per_segment: {_show(eps)}: {sum(eps)} elements in all; at "
                       f"most {MAX_ELEMENTS} are allowed")
        else:
            mesh_ok = True
    else:
        mesh_ok = _check_node_list(b, out)
    # modes: at least one for a flexible boom, no more than the mesh has
    m = b.modes
    if not b.rigid and m.axial + m.bending_foot_span + m.bending_tip_span == 0:
        out.append("boom.modes: 0 modes in all: a flexible boom needs at least one (or set "
                   "boom.rigid: true)")
    if mesh_ok:
        s_nodes = b.mesh_nodes_m()
        a = min(range(len(s_nodes)), key=lambda k: abs(s_nodes[k] - b.bracket_station_m))
        avail = {"axial": len(s_nodes) - 1, "bending_foot_span": 2 * a - 1,
                 "bending_tip_span": 2 * (len(s_nodes) - 1 - a)}
        span = {"axial": "the boom", "bending_foot_span": "the foot span A0-A",
                "bending_tip_span": "the tip span A-C"}
        for fam, cap in avail.items():
            k = getattr(m, fam)
            if k > cap:
                out.append(f"boom.modes.{fam}: {k}: must be <= {cap}, the degrees of freedom of "
                           f"{span[fam]} in this mesh (refine the mesh for more modes)")
    return out


def _check_node_list(b: Boom, out: list[str]) -> bool:
    """boom.node_stations_m: 0, A, every station and the tip, strictly increasing."""
    nodes, L = b.node_stations_m, b.length_m
    n0 = len(out)
    key = "boom.node_stations_m"
    if len(nodes) < 2:
        out.append(f"{key}: {_show(nodes)}: must list at least the nodes 0, "
                   f"boom.bracket_station_m and boom.length_m")
        return False
    if nodes[0] != 0.0:
        out.append(f"{key}[0]: {_g(nodes[0])}: must be 0 (the first node is the boom foot A0)")
    for i in range(1, len(nodes)):
        if nodes[i] <= nodes[i - 1]:
            out.append(f"{key}[{i}]: {_g(nodes[i])}: must be larger than the previous node "
                       f"{_g(nodes[i - 1])} (nodes strictly increasing)")
            break
    if abs(nodes[-1] - L) > STATION_TOL_M:
        out.append(f"{key}[{len(nodes) - 1}]: {_g(nodes[-1])}: must equal boom.length_m = {_g(L)} "
                   f"(the last node is the tip C)")

    def has(s):
        return any(abs(x - s) <= STATION_TOL_M for x in nodes)

    if not has(b.bracket_station_m):
        out.append(f"{key}: {_show(nodes)}: no node at the bracket station A, "
                   f"boom.bracket_station_m = {_g(b.bracket_station_m)}; the mesh needs a node there")
    for i, s in enumerate(b.stations[1:-1], start=1):
        if not has(s.s_m):
            label = f" ({s.name})" if s.name else ""
            out.append(f"{key}: {_show(nodes)}: no node at boom.stations[{i}].s_m = {_g(s.s_m)}"
                       f"{label}; every station must be a node")
    if len(nodes) - 1 > MAX_ELEMENTS:
        out.append(f"{key}: {len(nodes)} nodes: at most {MAX_ELEMENTS} elements are allowed")
    return len(out) == n0


def _check_motion(m: Motion) -> list[str]:
    out = []
    lo, hi = m.working_range_deg
    if not (-90 < lo < hi < 90):
        out.append(f"motion.working_range_deg: {_show([lo, hi])}: must be [low, high] with "
                   f"-90 < low < high < 90 (deg)")
    times = m.times_s
    for i, t_s in enumerate(times):
        r = m.ramp_s(t_s)
        if 2 * r >= t_s:
            key = m.ramp_table_time(t_s)
            src = (f"motion.ramp_s_by_time[{_g(key)}]" if key is not None
                   else "motion.ramp_fraction_of_time")
            out.append(f"motion.times_s[{i}]: {_g(t_s)}: shorter than its two ramps of {_g(r)} s "
                       f"({src}); the motion time must be longer than {_g(2 * r)} s")
    for t_s, r in m.ramp_s_by_time.items():
        if 2 * r >= t_s and not any(math.isclose(t_s, x, rel_tol=1e-9) for x in times):
            out.append(f"motion.ramp_s_by_time[{_g(t_s)}]: {_g(r)}: two ramps of {_g(r)} s do not "
                       f"fit in the motion time {_g(t_s)} s; must be less than {_g(t_s / 2)} s")
    return out


def _plausible_values(cfg: CraneConfig, key: str):
    """(key path, value) for a PLAUSIBLE key, with ``[]`` expanded over the list."""
    items = [("", cfg)]
    for part in key.split("."):
        name, each = (part[:-2], True) if part.endswith("[]") else (part, False)
        nxt = []
        for path, obj in items:
            val = getattr(obj, name, None)
            p = f"{path}.{name}" if path else name
            if val is None:
                continue
            if each:
                nxt.extend((f"{p}[{i}]", v) for i, v in enumerate(val))
            else:
                nxt.append((p, val))
        items = nxt
    return items


def _check_plausible(cfg: CraneConfig) -> list[str]:
    """Values no crane can have (PLAUSIBLE), and null where a value is required."""
    out = []
    for key, (lo, hi) in PLAUSIBLE.items():
        for path, v in _plausible_values(cfg, key):
            if not lo <= v <= hi:
                from .config_errors import _key_unit  # only for a message (start-up time)

                unit = _key_unit(key.split(".")[-1].rstrip("[]"))
                out.append(f"{path}: {_g(v)}: outside the plausible range {lo:g} .. {hi:g} {unit} "
                           f"for a crane (README, plausibility bounds)".replace("  ", " "))
    ch = cfg.chart
    if ch.safety_factor is None and ch.stability_percent is None:
        out.append("chart.safety_factor: null: give a safety factor > 1 (or set "
                   "chart.stability_percent) to rate the chart")
    for key, values in (("chart.radii_m", ch.radii_m), ("motion.times_s", cfg.motion.times_s),
                        ("motion.directions", cfg.motion.directions)):
        for i, v in enumerate(values):
            j = next((j for j, w in enumerate(values[:i]) if w == v or (
                not isinstance(v, str) and math.isclose(w, v, rel_tol=1e-9))), None)
            if j is not None:
                out.append(f"{key}[{i}]: {_g(v)}: given twice (also item {j}); give each once")
                break
    for i, t_s in enumerate(cfg.motion.times_s):
        steps = t_s / cfg.solver.output_step_s
        if steps > MAX_OUTPUT_STEPS:
            out.append(f"solver.output_step_s: {_g(cfg.solver.output_step_s)}: gives {_d(steps)} "
                       f"output steps for motion.times_s[{i}] = {_g(t_s)} s; at most "
                       f"{MAX_OUTPUT_STEPS} per run (a step of at least "
                       f"{_d(t_s / MAX_OUTPUT_STEPS)} s)")
            break
    return out


def _check_crane(cfg: CraneConfig) -> list[str]:
    """Checks across sections: plausibility, piston in cylinder, linkage vs working range,
    chart radii."""
    out: list[str] = _check_plausible(cfg)
    if out:
        return out  # the geometry of implausible numbers is not worth evaluating
    pi, cy = cfg.piston, cfg.cylinder
    if pi.outer_diameter_m >= cy.inner_diameter_m:
        out.append(f"piston.outer_diameter_m: {_g(pi.outer_diameter_m)}: must be less than "
                   f"cylinder.inner_diameter_m = {_g(cy.inner_diameter_m)} m (the piston runs "
                   f"inside the cylinder)")
    s_D = cfg.boom.bracket_station_m + cfg.bracket.eye_along_m
    if not 0 < s_D < cfg.boom.length_m:
        out.append(f"bracket.eye_along_m: {_g(cfg.bracket.eye_along_m)}: puts the rod eye D at "
                   f"{_d(s_D)} m along the boom; D must lie between A0 and the tip, so the value "
                   f"must be between {_d(-cfg.boom.bracket_station_m)} and "
                   f"{_d(cfg.boom.length_m - cfg.boom.bracket_station_m)} m")
        return out
    out.extend(_check_linkage(cfg))
    out.extend(_check_counterweight(cfg))
    if cfg.footprint is not None:
        out.extend(_check_footprint(cfg))
    return out


def _check_counterweight(cfg: CraneConfig) -> list[str]:
    c, p = cfg.chassis, cfg.points
    if c.counterweight_N > 0 and c.counterweight_x_m is None:
        return [f"chassis.counterweight_x_m: missing: needed with chassis.counterweight_N = "
                f"{_g(c.counterweight_N)} (x of its centre in the boom plane, m)"]
    if c.counterweight_N > 0:
        x = (c.weight_N * p.chassis_cg_x_m + c.counterweight_N * c.counterweight_x_m) / \
            (c.weight_N + c.counterweight_N)
        rear, front = p.jack_rear_m[0], p.jack_front_m[0]
        if not rear < x < front:
            return [f"chassis.counterweight_x_m: {_g(c.counterweight_x_m)}: puts the centre of "
                    f"chassis.weight_N + chassis.counterweight_N at x = {_d(x)} m, outside the "
                    f"jacks ({_g(rear)} .. {_g(front)} m): the crane tips without a load"]
    return []


def _check_footprint(cfg: CraneConfig) -> list[str]:
    """The four jacks form a convex polygon (front right, front left, rear left, rear right
    anticlockwise in plan)."""
    f = cfg.footprint
    names = ("jack_front_right_m", "jack_front_left_m", "jack_rear_left_m", "jack_rear_right_m")
    pts = [getattr(f, n) for n in names]
    bad = []
    for i in range(4):
        a, b, q = pts[i - 1], pts[i], pts[(i + 1) % 4]
        turn = (b[0] - a[0]) * (q[1] - b[1]) - (b[1] - a[1]) * (q[0] - b[0])
        if not turn > 0:
            bad.append(f"footprint.{names[i]}: {_show(list(b))}: the jacks must form a convex "
                       f"polygon in the order front right, front left, rear left, rear right "
                       f"(anticlockwise in plan, y to the left): it turns the wrong way at this jack")
    return bad


def footprint_problems(cfg: CraneConfig) -> list[str]:
    """Weights and positions of a (convex) footprint: the carrier keeps a positive weight, the
    slew axis and the carrier's centre lie inside the jacks. Run before any work with the
    other preflight checks (:mod:`checks`), after the unloaded-stability check."""
    f, c = cfg.footprint, cfg.chassis
    if f is None or _check_footprint(cfg):
        return []
    import numpy as np

    from .slewing import footprint_from_config, support_edges

    if not f.superstructure_weight_N < c.weight_N:
        return [f"footprint.superstructure_weight_N: {_g(f.superstructure_weight_N)}: must be "
                f"less than chassis.weight_N = {_g(c.weight_N)} N (the carrier keeps the rest)"]
    with np.errstate(all="ignore"):  # absurd coordinates are reported below, not warned about
        fp = footprint_from_config(cfg)
        edges = support_edges(fp.jacks_xy_m)
    out = []
    for what, key, xy in (("the slew axis", "footprint.slew_axis_y_m", fp.slew_axis_xy_m),
                          ("the carrier's centre", "footprint.superstructure_cg_x_m",
                           fp.carrier_cg_xy_m)):
        with np.errstate(all="ignore"):
            outside = ((np.asarray(xy) - edges.point_m) * edges.normal).sum(-1)
        if not (np.isfinite(outside).all() and outside.max() < 0):
            out.append(f"{key}: puts {what} at ({_d(xy[0])}, {_d(xy[1])}) m, outside the "
                       f"jacks' polygon")
    return out


def _check_rating_basis(ch: Chart) -> list[str]:
    """Exactly one rating basis: chart.safety_factor XOR chart.stability_percent."""
    f, p = ch.safety_factor, ch.stability_percent
    if f is not None and p is not None:
        return [f"chart.safety_factor: {_g(f)}: give either chart.safety_factor or "
                f"chart.stability_percent (= {_g(p)}), not both: the rating basis must be single"]
    if f is None and p is None:
        given = "null" if "safety_factor" in ch.model_fields_set else "missing required key"
        return [f"chart.safety_factor: {given}; the rating basis is either "
                "chart.safety_factor (rated = tipping load / factor, > 1) or "
                "chart.stability_percent (rated = tipping load x percent / 100, in (0, 100])"]
    return []


def _check_plots(cfg: CraneConfig) -> list[str]:
    """plots.stations: known names, distances on the boom."""
    out: list[str] = []
    names = cfg.station_names_m()
    L = cfg.boom.length_m
    for i, spec in enumerate(cfg.plots.stations):
        key = f"plots.stations[{i}]"
        if isinstance(spec, str) and spec not in names:
            out.append(f"{key}: {spec!r}: unknown station; use a distance from A0 in m or one of "
                       f"{', '.join(names)}")
        elif isinstance(spec, float) and not -STATION_TOL_M <= spec <= L + STATION_TOL_M:
            out.append(f"{key}: {_g(spec)}: outside the boom; must be in [0, boom.length_m = "
                       f"{_g(L)}] m")
    return out


def _check_linkage(cfg: CraneConfig) -> list[str]:
    """Stroke, dead point and radii over the working range, guarded against overflow."""
    import numpy as np

    from .kinematics import CraneGeometry  # local: geometry needs a valid config

    out: list[str] = []
    p = cfg.points
    lo, hi = cfg.motion.working_range_deg
    key = "motion.working_range_deg"
    try:
        with np.errstate(all="ignore"):
            g = CraneGeometry.from_config(cfg)
            # s(θ)² = K0 + 2 (P cos θ + Q sin θ): a dead point where -P sin θ + Q cos θ = 0
            ax, ay = g.A0[0] - g.B0[0], g.A0[1] - g.B0[1]
            dx, dy = g.eye_local
            P, Q = ax * dx + ay * dy, ay * dx - ax * dy
            heads = {ang: float(g.piston_head_position_m(math.radians(ang))) for ang in (lo, hi)}
            r_lo = float(g.radius_m(math.radians(max(abs(lo), abs(hi)))))
            r_hi = float(g.radius_m(math.radians(min(max(0.0, lo), hi))))
    except Exception as exc:
        return [f"points: the linkage geometry cannot be evaluated ({type(exc).__name__}: "
                f"{_one_line(str(exc))})"]
    if not all(math.isfinite(x) for x in (P, Q, r_lo, r_hi, *heads.values())):
        inputs = {"points.boom_foot_A0_m": max(map(abs, p.boom_foot_A0_m)),
                  "points.cylinder_base_B0_m": max(map(abs, p.cylinder_base_B0_m)),
                  "points.slew_axis_x_m": abs(p.slew_axis_x_m),
                  "boom.length_m": cfg.boom.length_m,
                  "boom.bracket_station_m": cfg.boom.bracket_station_m,
                  "bracket.eye_offset_m": cfg.bracket.eye_offset_m,
                  "bracket.eye_along_m": abs(cfg.bracket.eye_along_m),
                  "piston.length_m": cfg.piston.length_m}
        worst = max(inputs, key=inputs.get)
        return [f"{worst}: {_g(inputs[worst])}: too large to evaluate the linkage geometry "
                f"(the lengths of the crane must be realistic, in m)"]
    if P == 0 and Q == 0:
        out.append(f"{key}: {_show([lo, hi])}: the cylinder length does not change with the boom "
                   f"angle (points.cylinder_base_B0_m and the rod eye D)")
        return out
    dead = math.degrees(math.atan2(Q, P))
    for k in range(-2, 3):
        th = dead + 180.0 * k
        if lo - 1e-9 <= th <= hi + 1e-9:
            out.append(f"{key}: {_show([lo, hi])}: the lift cylinder passes its dead point at "
                       f"{_d(th)} deg (its length is not monotonic there); the range must stay "
                       f"on one side of it")
            break
    for ang, head in heads.items():
        if head < 0:
            out.append(f"{key}: {_g(ang)}: puts the piston head {_d(-head)} m behind B0 (the "
                       f"cylinder cannot retract that far; stroke range 0 .. "
                       f"cylinder.length_m = {_g(cfg.cylinder.length_m)} m)")
        elif head > cfg.cylinder.length_m:
            out.append(f"{key}: {_g(ang)}: puts the piston head {_d(head)} m from B0, past the "
                       f"cylinder length cylinder.length_m = {_g(cfg.cylinder.length_m)} m")
    edge = p.jack_front_m[0]
    radii = list(enumerate(cfg.chart.radii_m))
    outside = [(i, r) for i, r in radii if not r_lo - 1e-9 <= r <= r_hi + 1e-9]
    inside = [(i, r) for i, r in radii if (i, r) not in outside and r + p.slew_axis_x_m <= edge]
    allowed = f"outside the radii of the working range motion.working_range_deg, " \
              f"[{_d(r_lo)}, {_d(r_hi)}] m"
    tipping = f"must be more than {_d(edge - p.slew_axis_x_m)} m (the tip beyond the tipping " \
              f"edge points.jack_front_m x = {_g(edge)} m)"
    for bad, text in ((outside, allowed), (inside, f"puts the tip inside the tipping edge; {tipping}")):
        if len(bad) == 1:
            out.append(f"chart.radii_m[{bad[0][0]}]: {_g(bad[0][1])}: {text}")
        elif bad:
            out.append(f"chart.radii_m: {_show([r for _, r in bad])} (items "
                       f"{', '.join(str(i) for i, _ in bad)}): {text}")
    return out


def check_consistency(cfg: CraneConfig) -> list[str]:
    """All cross-field checks of a configuration; each message is 'key.path: value: allowed'.

    (The model validators run these on construction; this is for an already built config,
    e.g. one made with ``model_copy(update=...)``.)"""
    out: list[str] = []
    for check, obj in ((_check_points, cfg.points), (_check_boom, cfg.boom),
                       (_check_piston, cfg.piston), (_check_cylinder, cfg.cylinder),
                       (_check_motion, cfg.motion), (_check_crane, cfg), (_check_plots, cfg),
                       (_check_rating_basis, cfg.chart)):
        out.extend(check(obj))
    return out


def _one_line(s: str) -> str:
    return " ".join(str(s).split())


def _show(v, limit: int = 60) -> str:
    """A given value as the user would write it in YAML, on one line and at most ~limit chars."""
    def rec(x, depth=0) -> str:
        if depth > 3:
            return "..."
        if x is None:
            return "null"
        if isinstance(x, (bool, float)):
            return _g(x)
        if isinstance(x, int):
            return _g(x)
        if isinstance(x, str):
            return repr(x if len(x) <= limit else x[:limit] + "...")
        if isinstance(x, (list, tuple)):
            return "[" + ", ".join(rec(y, depth + 1) for y in list(x)[:20]) + \
                (", ...]" if len(x) > 20 else "]")
        if isinstance(x, dict):
            items = list(x.items())[:20]
            return "{" + ", ".join(f"{rec(k, depth + 1)}: {rec(y, depth + 1)}" for k, y in items) + \
                (", ...}" if len(x) > 20 else "}")
        return _one_line(repr(x))

    try:
        s = _one_line(rec(v))
    except Exception:  # pragma: no cover - defensive
        s = "<value>"
    return s if len(s) <= limit else s[: limit - 3] + "..."


def parse_config(data: dict, source: str = "") -> CraneConfig:
    """Validate a mapping into a :class:`CraneConfig`, raising :class:`ConfigError`."""
    if not isinstance(data, dict):
        if data is None:
            problem = "the file is empty"
        else:
            problem = f"{_show(data)}: not a mapping"
        raise ConfigError([f"top level: {problem}; expected a mapping with the keys "
                           f"{', '.join(CraneConfig.model_fields)}"], source)
    try:
        return CraneConfig.model_validate(data)
    except ValidationError as err:
        from .config_errors import format_validation_error

        raise ConfigError(format_validation_error(err), source) from None
    except RecursionError:
        raise ConfigError(["top level: the data is nested too deeply"], source) from None


# --------------------------------------------------------------------------------------------
# YAML reading: syntax errors with line numbers, duplicate keys rejected
# --------------------------------------------------------------------------------------------
_MERGE_TAG = "tag:yaml.org,2002:merge"


def _duplicate_keys(loader: yaml.SafeLoader, node, path: str = "") -> list[str]:
    """'key.path: duplicate key at line N (first at line M)' for every repeated mapping key."""
    out: list[str] = []
    stack = [(node, path)]
    seen_nodes: set[int] = set()
    while stack:
        nd, p = stack.pop()
        if id(nd) in seen_nodes:  # aliases
            continue
        seen_nodes.add(id(nd))
        if isinstance(nd, yaml.MappingNode):
            first: dict = {}
            for k, v in nd.value:
                if not isinstance(k, yaml.ScalarNode) or k.tag == _MERGE_TAG:
                    continue
                try:
                    key = loader.construct_object(k)
                    hash(key)
                except Exception:
                    key = k.value
                name = str(key)
                sub = (f"{p}.{name}" if p else name) if name.isidentifier() else f"{p}[{name}]"
                if key in first:
                    out.append(f"{sub}: duplicate key at line {k.start_mark.line + 1} (first "
                               f"given at line {first[key] + 1}); give each key once")
                else:
                    first[key] = k.start_mark.line
                stack.append((v, sub))
        elif isinstance(nd, yaml.SequenceNode):
            for i, v in enumerate(nd.value):
                stack.append((v, f"{p}[{i}]"))
    return sorted(out, key=lambda s: int(re.search(r"at line (\d+)", s).group(1)))


_YAML_HINTS = (
    ("expected <block end>", "check the indentation: keys of one mapping must line up"),
    ("mapping values are not allowed", "a second ':' on the line, or wrong indentation; "
                                       "quote text that contains ': '"),
    ("could not find expected ':'", "a key without ':', or wrong indentation"),
    ("found unhashable key", "a list or mapping cannot be a key"),
)


def _yaml_problem(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    problem = getattr(exc, "problem", None) or (str(exc).splitlines() or ["invalid YAML"])[0]
    if "\\t" in repr(problem) and "cannot start any token" in problem:
        problem = "a tab character; indent with spaces"
    context = getattr(exc, "context", None)
    cmark = getattr(exc, "context_mark", None)
    if context:
        at_line = (f" at line {cmark.line + 1}"
                   if cmark is not None and (mark is None or cmark.line != mark.line) else "")
        if problem.startswith("but "):
            problem = f"{context}{at_line}, {problem}"
        else:
            problem += f" ({context}{at_line})"
    for needle, hint in _YAML_HINTS:
        if needle in problem:
            problem += f"; {hint}"
            break
    return _one_line(f"YAML syntax error{where}: {problem}")


def _load_yaml_text(text: str, source: str):
    loader = None
    try:
        loader = yaml.SafeLoader(text)
        node = loader.get_single_node()
        if node is None:
            return None
        dups = _duplicate_keys(loader, node)
        if dups:
            raise ConfigError(dups, source)
        return loader.construct_document(node)
    except yaml.reader.ReaderError as exc:  # no mark: a character that YAML does not allow
        pos = exc.position if isinstance(exc.position, int) else 0
        line = text.count("\n", 0, pos) + 1
        col = pos - (text.rfind("\n", 0, pos) + 1) + 1
        raise ConfigError([f"YAML syntax error at line {line}, column {col}: character "
                           f"#x{exc.character:04x} is not allowed in YAML"
                           if isinstance(exc.character, int) else
                           f"YAML syntax error at line {line}, column {col}: {_one_line(exc.reason)}"],
                          source) from None
    except yaml.YAMLError as exc:
        raise ConfigError([_yaml_problem(exc)], source) from None
    except RecursionError:
        raise ConfigError(["YAML syntax error: the document is nested too deeply"], source) from None
    except (ValueError, OverflowError) as exc:  # e.g. an integer of 5000 digits
        raise ConfigError([f"YAML value cannot be read: {_one_line(str(exc))[:120]}"], source) from None
    finally:
        if loader is not None:
            loader.dispose()


def read_yaml(path: Path | str | None) -> tuple[dict, str]:
    """The raw mapping of a config file (or of the built-in COLES 930 when ``path`` is None)."""
    if path is None:
        text = resources.files("flexcrane_cli.data").joinpath(f"{BUILTIN_NAME}.yaml").read_text()
        source = f"<built-in {BUILTIN_NAME}>"
    else:
        path = Path(path)
        source = str(path)
        try:
            text = read_config_bytes(path).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigError([f"cannot read the config file: not UTF-8 text (byte "
                               f"{exc.object[exc.start]:#04x} at offset {exc.start})"],
                              source) from None
        except OSError as exc:
            raise ConfigError([f"cannot read the config file: {exc.strerror or exc}"],
                              source) from None
    return _load_yaml_text(text, source), source


def read_config_bytes(path: Path | str | None) -> bytes:
    """The bytes of a config file (the built-in one for None), refused above MAX_CONFIG_BYTES
    before it is read."""
    if path is None:
        return resources.files("flexcrane_cli.data").joinpath(f"{BUILTIN_NAME}.yaml").read_bytes()
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_CONFIG_BYTES:
            raise ConfigError([f"the file has {size} bytes: at most {MAX_CONFIG_BYTES} bytes are "
                               f"allowed for a crane description"], str(path))
        with open(path, "rb") as f:
            data = f.read(MAX_CONFIG_BYTES + 1)
    except OSError as exc:
        raise ConfigError([f"cannot read the config file: {exc.strerror or exc}"], str(path)) from None
    if len(data) > MAX_CONFIG_BYTES:  # a device or pipe without a size
        raise ConfigError([f"the file has more than {MAX_CONFIG_BYTES} bytes: at most "
                           f"{MAX_CONFIG_BYTES} are allowed for a crane description"], str(path))
    return data


def load_config(path: Path | str | None = None, data: bytes | None = None) -> CraneConfig:
    """Load and validate a crane description; ``None`` gives the built-in COLES 930. With
    ``data`` (the file's bytes, read once by the caller) the file is not read again."""
    if data is None:
        yaml_data, source = read_yaml(path)
    else:
        source = str(path) if path is not None else f"<built-in {BUILTIN_NAME}>"
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ConfigError([f"cannot read the config file: not UTF-8 text (byte "
                               f"{exc.object[exc.start]:#04x} at offset {exc.start})"], source) from None
        yaml_data = _load_yaml_text(text, source)
    return parse_config(yaml_data, source)


_SAFE_NAME_RE = re.compile(r"^\w[\w.+-]*$")


def config_name(path: Path | str | None) -> str:
    return BUILTIN_NAME if path is None else Path(path).stem


def check_output_name(name: str, path) -> None:
    """The output folder named after a config file must be a plain folder name inside --out."""
    if not _SAFE_NAME_RE.match(name) or name in (".", ".."):
        raise ConfigError([f"the file name gives the output folder name {name!r}, which is not a "
                           f"plain folder name: rename the file (letters, digits, '_', '-', '.', "
                           f"'+', not starting with '.' or '-')"], str(path))
