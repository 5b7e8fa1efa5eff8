# MADE-UP CRANE, not a real product: a plausible second layout to exercise the tool beyond the
# COLES 930 (docs/model.md). Every value here is invented, chosen to be physically sensible for
# a 15 t class mobile crane; do not use its charts for anything but testing the software.
# Layout: a 23 m boom; the lift cylinder lies ABOVE the boom and pulls the rod eye back
# (it retracts to raise the boom); jacks spaced 7.4 m with the rear jack far behind the boom
# foot; a counterweighted chassis; 15 boom elements. SI units (m, kg, N, s, Pa); degrees.
name: Demo rear-pull crane (made up)
gravity_m_s2: 9.81

# Fixed frame n (docs/model.md §1): O on the ground below the boom foot, x towards the load.
points:
  boom_foot_A0_m: [0.0, 2.2]
  cylinder_base_B0_m: [-3.2, 3.4]     # behind and above the boom foot, on the superstructure
  jack_front_m: [4.0, 0.0]            # tipping edge
  jack_rear_m: [-3.4, 0.0]            # jack span 7.4 m
  chassis_cg_x_m: -0.6                # counterweighted: behind the boom foot
  slew_axis_x_m: -0.4                 # R = 23 cos(theta) + 0.4

chassis:
  weight_N: 330000.0

# Body 1: the boom, flexible.
boom:
  length_m: 23.0
  bracket_station_m: 3.2              # A: the rod eye bracket near the foot
  youngs_modulus_Pa: 2.1e+11
  density_kg_m3: 7850.0
  section:
    shape: box
    wall_thickness_m: 0.012
    chamfer_m: 0.0                    # a plain box
  stations:
    - {name: A0, s_m: 0.0, height_m: 0.70, width_m: 0.50}
    - {name: G, s_m: 1.6, height_m: 1.00, width_m: 0.62}
    - {name: C, s_m: 23.0, height_m: 0.50, width_m: 0.38}
  elements_per_segment: [2, 2, 11]    # 15 elements: A0-G, G-A, A-C
  gauss_points: 4
  modes:
    axial: 1
    bending_foot_span: 1
    bending_tip_span: 2
  damping_ratio: 0.02
  rigid: false

# Body 2: bracket rod A0-D; D above the boom chord, 0.7 m from it, 0.2 m ahead of A.
bracket:
  eye_side: above
  eye_offset_m: 0.7
  eye_along_m: 0.2
  diameter_m: 0.04
  density_kg_m3: 7850.0

# Body 3: piston + rod from the piston head B to the rod eye D.
piston:
  length_m: 4.2
  outer_diameter_m: 0.16
  wall_thickness_m: 0.025
  density_kg_m3: 7850.0

# Body 4: cylinder tube from B0 (the oil column between B0 and the piston head).
cylinder:
  length_m: 3.0
  inner_diameter_m: 0.22
  outer_diameter_m: 0.25
  density_kg_m3: 7850.0
  oil_density_kg_m3: 860.0

rope:
  initial_length_m: 2.0                 # the load hangs 0.2 m above the ground (jack contacts at y = 0) at 0 deg

motion:
  profile: cycloidal
  working_range_deg: [0.0, 70.0]
  times_s: [20.0, 10.0]
  directions: [up, down]
  ramp_s_by_time: {20.0: 1.5, 10.0: 1.0}
  ramp_fraction_of_time: 0.06
  hook_load_kN: 40.0

solver:
  method: Radau
  rtol: 1.0e-4                        # the whole chart converged (docs/numerics.md, issue 22)
  atol: 1.0e-7
  output_step_s: 0.01
  max_drift_m: 1.0e-8

validity:
  max_swing_deg: 10.0
  max_tip_deflection_fraction: 0.02

chart:
  radii_m: [12, 17, 22]
  tolerance_kN: 0.5
  scan_factors_of_rigid: [0.97, 1.03]
  fragility_fraction_of_load: 0.05
  check_relative_tolerance: 0.005
  safety_factor: 1.5
  structural_limit_kN: 147.0          # 15 t
