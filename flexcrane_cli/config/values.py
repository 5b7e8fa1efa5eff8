"""Value types of a crane description and their limits: the scalar converters (numbers must be
finite, booleans true/false, a number written with a unit gets a hint in the key's unit) and
the resource and plausibility bounds (docs/robustness.md, "Plausibility bounds").

Converters raise ``PydanticCustomError`` with our own types; the wording is made by
:mod:`.validation_errors`, which knows the key path."""
from __future__ import annotations

import math
import re
from typing import Annotated, Literal, Union

import annotated_types as at
from pydantic import BeforeValidator
from pydantic_core import PydanticCustomError

#: Tolerance (m) for "equal" stations along the boom (last station = tip, node lists).
STATION_TOL_M = 1e-9
#: Upper limit of the total number of boom elements (the FE matrices are dense).
MAX_ELEMENTS = 1000
#: Whole numbers (counts) beyond this are typos, not meshes.
MAX_COUNT = 10**9
#: A crane description larger than this is refused before it is read (docs/robustness.md, "Limits").
MAX_CONFIG_BYTES = 1 << 20
#: Chart radii and motion times of one crane (each radius is a chart point of every curve,
#: each motion time two curves), plotted stations of ``simulate`` and entries of
#: chart.manufacturer_kN (docs/limits.md).
MAX_CHART_RADII = 500
MAX_MOTION_TIMES = 50
MAX_PLOT_STATIONS = 50
MAX_MANUFACTURER_POINTS = 500
#: Radii (m) of chart.manufacturer_kN: a manufacturer's chart lies within the boom's reach.
MANUFACTURER_RADIUS_M = (1e-3, 500.0)
#: Output steps of one run allowed by solver.output_step_s (simulate.MAX_OUTPUT_STEPS is the
#: bound of the refined grid, checked with the model).
MAX_OUTPUT_STEPS = 200_000

#: Physical plausibility bounds (inclusive, in the key's unit): a value outside cannot
#: describe a mobile crane (5 t .. 100 t cranes use about a tenth to a hundredth of each
#: range). Documented in the docs/robustness.md, "Plausibility bounds". ``[]`` = every list item.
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
    # load cases (docs/load_cases.md): in-service wind well past a storm, air from high
    # mountains to cold sea level, slopes a crane can stand on, hoists of real cranes
    "wind.speed_m_s": (0.0, 70.0),
    "wind.air_density_kg_m3": (0.5, 2.0),
    "wind.load_area_m2_per_t": (0.0, 100.0),
    "wind.load_area_m2": (0.0, 1e4),
    "wind.load_drag_coefficient": (0.0, 5.0),
    "wind.boom_drag_coefficient": (0.0, 5.0),
    "ground.tilt_percent": (0.0, 30.0),
    "ground.tilt_direction_deg": (-360.0, 360.0),
    "hoist.hook_speed_m_s": (1e-3, 10.0),
    "hoist.rope_axial_stiffness_N": (1e3, 1e11),
    "hoist.parts_of_line": (1, 100),
}


#: Numerical settings and validity limits within what the product has verified (inclusive;
#: docs/numerics.md, measured by benchmarks/convergence_solver.py): beyond them a chart's
#: numbers or its "ok" flags are not what was checked. ``[]`` = every list item.
NUMERICAL_BOUNDS = {
    "solver.rtol": (1e-8, 1e-3),
    "solver.atol": (1e-10, 1e-4),
    "solver.output_step_s": (1e-4, 0.02),
    "solver.max_drift_m": (1e-12, 1e-6),
    "chart.scan_factors_of_rigid[]": (0.5, 2.0),
    "chart.check_relative_tolerance": (1e-4, 0.05),
    "validity.max_swing_deg": (0.1, 20.0),
    "validity.max_tip_deflection_fraction": (1e-4, 0.05),
    "validity.max_buckling_ratio": (0.01, 0.5),
}


#: Why a name may not start a formula: names reach CSV cells (docs/limits.md).
FORMULA_TEXT = ("text may not start with '=', '+', '-' or '@' (nor have one after a ',', ';' or "
                "tab), nor hold a line break: a spreadsheet reads a CSV cell starting so as a "
                "formula (docs/limits.md)")
_FORMULA_RE = re.compile(r"(^|[,;\t])\s*[=+\-@]|[\r\n]")


def starts_formula(text: str) -> bool:
    """Whether a text would start a formula in a CSV cell (also after a cell separator: the
    '#' header lines of rated_chart.csv split at commas), or breaks a line."""
    return bool(_FORMULA_RE.search(text))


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


def _to_station(v):
    """A plotted station: a distance from A0 in m, or a station name (checked against the boom)."""
    if isinstance(v, str) and v.strip():
        return v.strip()
    if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
        return float(v)
    raise PydanticCustomError("cfg_station", "expected a distance from A0 in m or a station name")


PlotStation = Annotated[Union[float, str], BeforeValidator(_to_station), _Kind("station")]
