# COLES Mobile 930 (10 t), the crane of "Tipping loads of mobile cranes with flexible booms".
# The model is described in docs/model.md. SI units throughout (m, kg, N, s, Pa); angles in
# degrees. Values marked "assumed" are not in the paper's text (its figures are missing); they
# are the named assumptions of docs/model.md §9.
name: COLES Mobile 930
gravity_m_s2: 9.81

# Fixed frame n: origin O below the boom foot at the height of the cylinder base pivot,
# x horizontal towards the load, y vertically up (docs/model.md §1; a reconstruction of Figure 2).
points:
  boom_foot_A0_m: [0.0, 0.805]        # OA0 = 805 mm
  cylinder_base_B0_m: [2.35, 0.0]     # OB0 = 2350 mm
  jack_front_m: [4.60, -1.77]         # jack B, load side: the tipping edge (B2 = 2.25, B1 = 1.77)
  jack_rear_m: [-0.90, -1.77]         # jack A (jack span A = 5.50 m)
  chassis_cg_x_m: 1.23                # weight F_C acts here (C = 3.37 m from jack B)
  chassis_cg_y_m: -0.50               # assumed: its height, 1.27 m above the jack contacts (used on a slope)
  slew_axis_x_m: 1.83                 # radius R = 19.5 cos(theta) - 1.83

chassis:
  weight_N: 200000.0                  # assumed: F_C, chassis + superstructure

# Body 1: the boom A0-C, flexible (finite elements + fixed-interface modes).
boom:
  length_m: 19.5                      # A0C: A0G 2000 + GC 17500
  bracket_station_m: 5.823            # A: lift-cylinder bracket, A0A = 5823
  youngs_modulus_Pa: 2.0e+11
  density_kg_m3: 5750.0
  section:
    shape: octagonal_box              # assumed (Figure 3 missing): h x b box, 45 deg chamfers
    wall_thickness_m: 0.010           # assumed
    chamfer_m: 0.06                   # assumed: chamfer leg of the outer contour
  stations:                           # h, b vary linearly between stations (assumed values)
    - {name: A0, s_m: 0.0, height_m: 0.55, width_m: 0.45}
    - {name: G, s_m: 2.0, height_m: 0.80, width_m: 0.56}
    - {name: C, s_m: 19.5, height_m: 0.40, width_m: 0.30}
  # Elements per segment between the breakpoints (stations and A): A0-G, G-A, A-C.
  elements_per_segment: [2, 2, 8]
  # or an explicit node list instead (must hold 0, A, every station and the tip):
  # node_stations_m: [0.0, 1.0, 2.0, 3.9115, 5.823, 7.532625, 9.24225, 10.951875, 12.6615,
  #                   14.371125, 16.08075, 17.790375, 19.5]
  gauss_points: 4                     # per element, for the varying A(s), I(s)
  modes:                              # fixed-interface modes (paper, section 3)
    axial: 1                          # A0 fixed
    bending_foot_span: 1              # A0-A: A0 hinged, A clamped
    bending_tip_span: 2               # A-C: A clamped, C free
    tip_force_correction: true        # second_order only: + static correction mode of the tip force
  damping_ratio: 0.02                 # Rayleigh, at the two lowest frequencies of the boom alone
  rigid: false                        # true: rigid boom (no modal coordinates)
  theory: second_order                # linear (the paper) or second_order (README "Second-order boom")

# Body 2: bracket rod A0-D, rigid, pivots at A0; D = A + AD perpendicular to the boom.
bracket:
  eye_side: below                     # the rod eye D (and the cylinder) below the boom chord
  eye_offset_m: 0.565                 # AD
  eye_along_m: 0.0                    # D straight across the chord from A (A0A perpendicular to AD)
  diameter_m: 0.025
  density_kg_m3: 7850.0

# Body 3: piston + rod from the piston head B to the rod eye D.
piston:
  length_m: 3.455                     # BD
  outer_diameter_m: 0.180
  wall_thickness_m: 0.020             # "spool thickness"
  density_kg_m3: 7850.0

# Body 4: cylinder tube from B0, with the oil column between B0 and the piston head.
cylinder:
  length_m: 3.44
  inner_diameter_m: 0.230
  outer_diameter_m: 0.246
  density_kg_m3: 7850.0
  oil_density_kg_m3: 870.0            # assumed

# Body 5: rigid massless rope pivoting at C with the hook load at its end.
rope:
  initial_length_m: 2.0               # assumed: l0 at the lowest boom angle (load height fixed)

motion:
  profile: cycloidal                  # cycloidal (equation 20) or trapezoidal
  working_range_deg: [0.0, 75.0]      # assumed: up = first to second, down = reverse
  times_s: [30.0, 10.0]
  directions: [up, down]
  ramp_s_by_time: {30.0: 1.5, 10.0: 1.0}   # paper: ramps of 1.5 s at T = 30 s, 1 s at T = 10 s
  ramp_fraction_of_time: 0.05         # assumed: ramp length for motion times not in the table
  hook_load_kN: 32.4                  # test load of the paper (default for simulate)

solver:
  method: Radau                       # implicit: the axial and foot-span modes (86, 118 Hz) are stiff
  rtol: 1.0e-4                        # the whole chart converged (docs/numerics.md, issue 22)
  atol: 1.0e-7
  output_step_s: 0.01
  max_drift_m: 1.0e-8

validity:                             # runs beyond these limits are flagged (docs/model.md §7)
  max_swing_deg: 10.0
  max_tip_deflection_fraction: 0.02   # of the boom length
  max_buckling_ratio: 0.3             # axial force state / critical one (1 / lambda_cr)

chart:
  radii_m: [4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17]
  tolerance_kN: 0.1                   # final bracket width of each dynamic tipping load
  scan_factors_of_rigid: [0.97, 1.03]  # first scan, x the first guess (rigid chart x static sag ratio)
  fragility_fraction_of_load: 0.05    # fragility band: loads where min F_A = +/-5 % of W
  check_relative_tolerance: 0.005     # --check: max(2 x tolerance_kN, 0.5 % of the stored load)
  safety_factor: 1.5                  # manufacturer's note: allowable = tipping / 1.5
  structural_limit_kN: 98.1           # assumed: the rated capacity of the 10 t crane caps the rated load

plots:                                # what `simulate` plots (README, "Plotted boom points")
  stations: [G, 10.75, tip]           # the paper's nodes 3, 8, 13: G, middle of G-C, tip C

# Load cases (docs/load_cases.md). The shipped charts are for still air on level ground (speed
# and tilt 0 change nothing); `crane-chart sweep --wind 0,9.8,13.9` charts other wind speeds with
# the areas and coefficients below, `crane-chart simulate --motion lift_off` lifts the load off.
wind:                                 # horizontal, in the boom plane, pushing the load outward
  speed_m_s: 0.0                      # still air
  air_density_kg_m3: 1.25
  load_area_m2_per_t: 1.0             # assumed: c x A = 1.2 m2 per t, as load charts assume
  load_drag_coefficient: 1.2
  boom_drag_coefficient: 1.6          # assumed: box section on its projected area
ground:
  tilt_percent: 0.0                   # level (ASME B30.5 rates on ground level within 1 %)
  tilt_direction_deg: 0.0             # the ground falls toward the load at slew angle 0
hoist:
  hook_speed_m_s: 0.5                 # assumed: steady hoisting speed of the hook
  rope_axial_stiffness_N: 1.2e+7      # assumed: E A of one fall (16 mm rope, ~120 mm2, ~100 GPa)
  parts_of_line: 4                    # assumed: 2.5 t per fall at the 10 t rating

# Slewing sectors (crane-chart sweep --slew ...): the outrigger footprint in plan and the part
# of the chassis weight that turns with the superstructure. All values here are assumptions
# (the paper is planar: it gives the jack span A = 5.50 m, not the outrigger width or the
# weight split). Plan: x as in points (the boom plane at slew angle 0), y lateral (left).
footprint:
  jack_front_right_m: [4.60, -2.05]   # assumed: outrigger width 4.10 m; x from points.jack_front_m
  jack_front_left_m: [4.60, 2.05]     # assumed
  jack_rear_left_m: [-0.90, 2.05]     # assumed; x from points.jack_rear_m
  jack_rear_right_m: [-0.90, -2.05]   # assumed
  slew_axis_y_m: 0.0                  # slew axis on the carrier's centre line
  superstructure_weight_N: 80000.0    # assumed: turntable, cab, winch, counterweight (of the 200 kN)
  superstructure_cg_x_m: 0.90         # assumed: 0.93 m behind the slew axis (carrier centre then 1.45 m)
  carrier_cg_y_m: 0.0
  superstructure_cg_z_m: 0.60         # assumed: height of the turning part's centre (frame of points)

# Slewing with the load swinging (crane-chart simulate --motion slew, sweep --slew-motion;
# docs/slewing_motion.md): the superstructure turns with the boom at the chart radius.
slewing:
  ramp_s: 1.5                         # slew drive ramps (cycloidal, as eq. 20 in angle)
  times_s: [20.0, 10.0]               # chart slew times for from_to_deg
  from_to_deg: [0.0, 90.0]            # from over the front to over the left side
  lateral_modes: 2                    # out-of-plane bending modes of the boom (flexible model)

# Outrigger pads (crane-chart sweep --outriggers, lift-check; docs/lift_planning.md): how the
# four pads share the load and what they press into the ground.
pads:
  support: equal_stiffness            # rigid carrier on four elastic pads of equal stiffness
  bearing_size_m: [0.50, 0.50]        # assumed: the float under each jack (m x m)
  allowed_pressure_kPa: 200.0         # assumed site value (firm ground): the mat size needed is reported
