# reference.yaml: the calibration procedure of seed 001: two reference trucks with known
# static axle loads, several speeds, several passes, on lane 1 and lane 2; each truck loaded and
# at a part load (weighed both times), which tells the heavy-vehicle term's factor from its
# offset (docs/calibration.md).
# Run: wim-sim reference -o reference.wcap
kind: reference
seed: 7
start_time: 2026-06-01T04:00:00Z
sample_rate_hz: 5000
station: {id: SIM-A9, name: "virtual test rig, A9-like modular joint"}
vehicle_dir: ../vehicles
types: [ref_truck3, ref_semi5, ref_truck3_part, ref_semi5_part]
road: {class: A}
run_gap_s: 8
lanes:
  - lane: 1
  - lane: 2
runs:
  - {type: ref_truck3, lane: 1, speeds_kmh: [5, 10, 30, 50, 70, 90, 110, 130], passes: 5, offset_sd_m: 0.15}
  - {type: ref_semi5, lane: 1, speeds_kmh: [5, 10, 30, 50, 70, 90, 110, 130], passes: 5, offset_sd_m: 0.15}
  - {type: ref_truck3, lane: 2, speeds_kmh: [5, 10, 30, 50, 70, 90, 110, 130], passes: 5, offset_sd_m: 0.15}
  - {type: ref_semi5, lane: 2, speeds_kmh: [5, 10, 30, 50, 70, 90, 110, 130], passes: 5, offset_sd_m: 0.15}
  - {type: ref_truck3_part, lane: 1, speeds_kmh: [5, 10, 30, 50, 70, 90, 110, 130], passes: 5, offset_sd_m: 0.15}
  - {type: ref_semi5_part, lane: 1, speeds_kmh: [5, 10, 30, 50, 70, 90, 110, 130], passes: 5, offset_sd_m: 0.15}
  - {type: ref_truck3_part, lane: 2, speeds_kmh: [5, 10, 30, 50, 70, 90, 110, 130], passes: 5, offset_sd_m: 0.15}
  - {type: ref_semi5_part, lane: 2, speeds_kmh: [5, 10, 30, 50, 70, 90, 110, 130], passes: 5, offset_sd_m: 0.15}
