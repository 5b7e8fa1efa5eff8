# A chart family of the MADE-UP demo crane (configs/demo_rear_pull.yaml) over three boom
# lengths: invented values to show the manufacturer's table (radius rows x boom-length columns
# with the boom angle and hook height beside each value; docs/lift_planning.md), not a real
# product. `crane-chart sweep configs/demo_boom_lengths_family.yaml` writes one chart folder
# per boom length under charts/demo-boom-lengths/ and the family table there
# (family_rated_t.csv/png). Each boom length moves the tip station C with it and has the chart
# radii its boom reaches (R = L cos(theta) + 0.4 m over 0..70 deg).
family: demo-boom-lengths
description: made-up demo crane, three boom lengths (not manufacturer data)
base: demo_rear_pull.yaml
options:
  boom_length:
    17m:
      boom.length_m: 17.0
      boom.stations[2].s_m: 17.0
      boom.elements_per_segment: [2, 2, 8]
      chart.radii_m: [8, 11, 14, 16]
    20m:
      boom.length_m: 20.0
      boom.stations[2].s_m: 20.0
      boom.elements_per_segment: [2, 2, 10]
      chart.radii_m: [8, 11, 14, 17, 19]
    23m:
      boom.length_m: 23.0
      boom.stations[2].s_m: 23.0
      boom.elements_per_segment: [2, 2, 11]
      chart.radii_m: [11, 14, 17, 20, 22]
