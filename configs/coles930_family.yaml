# A chart family: MADE-UP variants of the COLES Mobile 930 (not the manufacturer's
# configurations; the counterweight and the retracted outriggers are invented to show the
# family feature). `crane-chart sweep configs/coles930_family.yaml` writes one chart folder per
# member under charts/coles930-variants/ and the family summary there.
family: coles930-variants
base: coles930.yaml
set:
  chassis.counterweight_x_m: -0.60      # made up: counterweight centre 0.6 m behind the boom foot
  # kept at the former default: on the retracted member without counterweight a chart point
  # moves by 0.043 kN against the tight reference, more than issue 22's rule allows (0.025 kN),
  # at every tolerance (the 0.01 s output step's sampling; docs/numerics.md, "Convergence study")
  solver.rtol: 1.0e-5
variations:
  chassis.counterweight_N: [0.0, 15000.0, 30000.0]   # made up
options:
  outriggers:                           # made up: each option moves the front jacks together
    extended:
      points.jack_front_m: [4.60, -1.77]
      footprint.jack_front_right_m: [4.60, -2.05]
      footprint.jack_front_left_m: [4.60, 2.05]
      footprint.jack_rear_left_m: [-0.90, 2.05]
      footprint.jack_rear_right_m: [-0.90, -2.05]
    retracted:
      points.jack_front_m: [4.10, -1.77]
      footprint.jack_front_right_m: [4.10, -1.50]
      footprint.jack_front_left_m: [4.10, 1.50]
      footprint.jack_rear_left_m: [-0.90, 1.50]
      footprint.jack_rear_right_m: [-0.90, -1.50]
