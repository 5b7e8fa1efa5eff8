"""The crane description as data: a tree of pydantic models with ``extra='forbid'`` (unknown
keys are errors), read from YAML by :mod:`.reading` (docs/model.md §9: every number a config
value). Field types and limits are in :mod:`.values`, the cross-field checks in :mod:`.checks`;
every wrong input is reported as ONE line per problem, ``key.path: value: what is allowed``
(for example ``boom.stations[2].width_m: -0.3: must be > 0 (m)``); pydantic's own wording is
never shown."""
from __future__ import annotations

import math
from typing import Annotated, Optional

from pydantic import BaseModel, ConfigDict, Field, model_validator

from ..geometry.stations import DEFAULT_STATIONS, named_stations_m
from .checks import (_check_boom, _check_covered_motions, _check_crane, _check_cylinder,
                     _check_motion, _check_piston, _check_plots, _check_points,
                     _check_rating_basis, _check_safe_luffing, _check_slewing, _check_wind,
                     _raise_problems)
from .lift_planning import RATING_PRESETS, Pads, apply_rating_preset
from .values import (Count, Flag, NonNegative, Number, PlotStation, Point, Positive,
                     PositiveCount, Text, _choice, _Kind)

#: The chart's motion definitions (dynamics.motion.MOTION_KINDS; the config layer lies below
#: dynamics, tests/test_covered_motions.py keeps the two equal).
MOTION_DEFINITIONS = ("full", "from_radius", "to_radius", "lmi_stop")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, defer_build=True)


class Points(_Model):
    boom_foot_A0_m: Point = Field(description="boom foot pivot A0 (x, y) in m")
    cylinder_base_B0_m: Point = Field(description="lift-cylinder base pivot B0 (x, y) in m")
    jack_front_m: Point = Field(description="front (load-side) jack contact, the tipping edge")
    jack_rear_m: Point = Field(description="rear jack contact")
    chassis_cg_x_m: Number = Field(description="x of the chassis + superstructure weight")
    chassis_cg_y_m: Optional[Number] = Field(
        None, description="y of the chassis + superstructure weight (its centre's height in the "
                          "frame n); required with ground.tilt_percent > 0 (docs/load_cases.md)")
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
    counterweight_y_m: Optional[Number] = Field(None, description="y of the counterweight's "
                                                "centre; required with a counterweight and "
                                                "ground.tilt_percent > 0")


class Footprint(_Model):
    """Outrigger footprint in plan and the slewing weight split (docs/slewing.md).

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
    superstructure_cg_z_m: Optional[Number] = Field(
        None, description="height of the turning part's centre (frame of points; the "
                          "counterweight is taken at the same height); required by the slewing "
                          "motion (docs/slewing_motion.md)")


class Slewing(_Model):
    """The slewing motion with the load swinging (docs/slewing_motion.md): the superstructure
    turns from the first angle to the second with cycloidal (or motion.profile) ramps, as
    eq. 20 in angle, then rests for operator_motions.dwell_s."""

    ramp_s: Positive = Field(description="slew drive ramps (s), as eq. 20 in angle")
    times_s: list[Positive] = Field(min_length=1, description="chart slew times for from_to_deg (s)")
    from_to_deg: Point = Field(description="slew from the first angle to the second (deg; 0: the "
                                           "boom over the front, positive towards the left)")
    lateral_modes: Count = Field(2, ge=0, le=20, description="out-of-plane bending modes of "
                                 "the boom (cantilever clamped at A0) in the flexible slewing model")

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_slewing, self, "slewing")
        return self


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
    rtol: Number = Field(1e-4, gt=0, lt=1)  # docs/numerics.md, "Convergence study"
    atol: Number = Field(1e-7, gt=0)
    output_step_s: Positive = 0.01
    max_drift_m: Positive = 1e-8
    max_steps: PositiveCount = Field(
        1_000_000, description="integrator steps (accepted and rejected; the scipy engine: "
                               "accepted) allowed per run (one hook load's motion; the scipy "
                               "engine's batch counts as one run): a guard against a runaway "
                               "integration, far above any real run")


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
    rating_preset: Optional[_choice(*RATING_PRESETS)] = Field(
        None, description="rating basis from a standard instead of safety_factor or "
                          "stability_percent (docs/lift_planning.md): asme_b30_5_outriggers "
                          "(85 %), asme_b30_5_crawler (75 %), paper_manufacturer_1_5 (/ 1.5)")
    structural_limit_kN: Optional[Positive] = Field(
        None, description="cap of every rated load (the crane's structural rating), kN")
    manufacturer_kN: Optional[dict[Positive, Positive]] = Field(
        None, description="manufacturer's chart: radius (m) -> allowable load (kN), drawn beside "
                          "the results and compared in load_chart.csv")
    covered_motions: list[_choice(*MOTION_DEFINITIONS)] = Field(
        list(MOTION_DEFINITIONS), min_length=1,
        description="motion definitions the chart covers (docs/operator_motions.md): full (the "
                    "paper's full-range luffing), from_radius (start from rest at R), to_radius "
                    "(stop at R), lmi_stop (LMI cut-off at R); every motion time of "
                    "motion.times_s; the envelope and every rated column hold for all of them")

    @model_validator(mode="before")
    @classmethod
    def _rating_preset(cls, data):
        return apply_rating_preset(data)

    @model_validator(mode="after")
    def _single_rating_basis(self):
        _raise_problems(_check_rating_basis, self, "chart")
        _raise_problems(_check_covered_motions, self, "chart")
        return self


class Plots(_Model):
    """What `simulate` plots (docs/simulate.md, "Plotted boom points")."""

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


class Wind(_Model):
    """In-service wind, horizontal in the boom plane, pushing the load outward (docs/load_cases.md
    §1): q = ½ ρ v², drag F = q · c · A on the hook load and on the boom's projected area."""

    speed_m_s: NonNegative = Field(description="in-service wind speed v (the gust peak of the "
                                               "dynamic curves); 0: still air")
    air_density_kg_m3: Positive = Field(1.25, description="air density ρ")
    load_area_m2_per_t: Optional[NonNegative] = Field(
        None, description="projected area of the hook load per t of its mass (give this or "
                          "load_area_m2)")
    load_area_m2: Optional[NonNegative] = Field(
        None, description="projected area of the hook load, whatever its mass (give this or "
                          "load_area_m2_per_t)")
    load_drag_coefficient: NonNegative = Field(description="drag coefficient c of the hook load")
    boom_drag_coefficient: NonNegative = Field(
        description="drag coefficient of the boom on its projected area (section width x length "
                    "x sin of the boom's elevation)")

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_wind, self, "wind")
        return self


class Ground(_Model):
    """The stand's slope (docs/load_cases.md §2): gravity tilted in the boom plane toward the
    load (and, with a footprint, toward ``tilt_direction_deg`` in plan)."""

    tilt_percent: NonNegative = Field(description="slope of the stand in % (100 tan α), toward "
                                                  "the load: the worst case; 0: level")
    tilt_direction_deg: Number = Field(0.0, description="direction in plan in which the ground "
                                                        "falls, from the carrier's x (toward "
                                                        "the load at slew angle 0), for the "
                                                        "slewing sectors")


class Hoist(_Model):
    """Lifting the load off the ground (``simulate --motion lift_off``, docs/load_cases.md §3)."""

    hook_speed_m_s: Positive = Field(description="hoisting speed v_h of the hook when the "
                                                 "rope becomes taut (steady hoisting)")
    rope_axial_stiffness_N: Positive = Field(description="E·A of one fall of the hoist rope")
    parts_of_line: PositiveCount = Field(description="falls n between boom head and hook block: "
                                                     "rope stiffness k = n·EA/ℓ, ℓ the hanging "
                                                     "length")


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
    slewing: Optional[Slewing] = None
    wind: Optional[Wind] = None
    ground: Optional[Ground] = None
    hoist: Optional[Hoist] = None
    pads: Optional[Pads] = None

    @model_validator(mode="after")
    def _consistent(self):
        _raise_problems(_check_crane, self, "config")
        return self

    @model_validator(mode="after")
    def _plots_consistent(self):
        _raise_problems(_check_plots, self, "plots")
        return self

    def station_names_m(self) -> dict[str, float]:
        """Every station name a plotted point may use -> s in m (:mod:`~flexcrane_cli.geometry.stations`)."""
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
