# bench.yaml: the station configuration of the accuracy benchmark (tools/accuracy-bench,
# docs/accuracy.md): the virtual test rig's two lane segments and channel map, as in demo.yaml,
# without sources, outputs or archive. The benchmark appends the correction method and the
# site file (modes and calibration from wim-calibrate) to a copy of it. Every key:
# docs/configuration.md.
station:
  id: SIM-A9
  name: "virtual test rig, A9-like modular joint"
  road: A9
  direction: "rig"

lanes:
  - lane: 1
    joint: {segment_y0_m: 0.0}          # the rest as wim_joint_geometry_default()
    channels:
      - {name: L1_B1_F, stream: 1, index: 0, bar: 1, end: front}
      - {name: L1_B1_R, stream: 1, index: 1, bar: 1, end: rear}
      - {name: L1_B2_F, stream: 1, index: 2, bar: 2, end: front}
      - {name: L1_B2_R, stream: 1, index: 3, bar: 2, end: rear}
      - {name: L1_B3_F, stream: 1, index: 4, bar: 3, end: front}
      - {name: L1_B3_R, stream: 1, index: 5, bar: 3, end: rear}
      - {name: L1_GAP, stream: 1, index: 6, end: gap}
  - lane: 2
    joint: {segment_y0_m: 3.75}
    channels:
      - {name: L2_B1_F, stream: 2, index: 0, bar: 1, end: front}
      - {name: L2_B1_R, stream: 2, index: 1, bar: 1, end: rear}
      - {name: L2_B2_F, stream: 2, index: 2, bar: 2, end: front}
      - {name: L2_B2_R, stream: 2, index: 3, bar: 2, end: rear}
      - {name: L2_B3_F, stream: 2, index: 4, bar: 3, end: front}
      - {name: L2_B3_R, stream: 2, index: 5, bar: 3, end: rear}
      - {name: L2_GAP, stream: 2, index: 6, end: gap}
