# bench-4lane.yaml: the station configuration of wimd's real-time benchmark
# (tests/bench/wimd_live.py --four-lanes, docs/performance.md): the four lane segments of
# config/scenarios/bench-4lane.yaml, each with four support bars (8 load cells) and a gap
# sensor, 9 channels per lane in one stream per lane at 10 kHz. No sources, outputs or
# archive: the benchmark appends its own. Every key: docs/configuration.md.
station:
  id: SIM-4L
  name: "virtual test rig, four-lane carriageway, four bars per segment"
  road: A9
  direction: "rig"

lanes:
  - lane: 1
    joint: {segment_y0_m: 0.00, bar_y_m: [0.45, 1.40, 2.35, 3.30]}
    channels:
      - {name: L1_B1_F, stream: 1, index: 0, bar: 1, end: front}
      - {name: L1_B1_R, stream: 1, index: 1, bar: 1, end: rear}
      - {name: L1_B2_F, stream: 1, index: 2, bar: 2, end: front}
      - {name: L1_B2_R, stream: 1, index: 3, bar: 2, end: rear}
      - {name: L1_B3_F, stream: 1, index: 4, bar: 3, end: front}
      - {name: L1_B3_R, stream: 1, index: 5, bar: 3, end: rear}
      - {name: L1_B4_F, stream: 1, index: 6, bar: 4, end: front}
      - {name: L1_B4_R, stream: 1, index: 7, bar: 4, end: rear}
      - {name: L1_GAP, stream: 1, index: 8, end: gap}
  - lane: 2
    joint: {segment_y0_m: 3.75, bar_y_m: [0.45, 1.40, 2.35, 3.30]}
    channels:
      - {name: L2_B1_F, stream: 2, index: 0, bar: 1, end: front}
      - {name: L2_B1_R, stream: 2, index: 1, bar: 1, end: rear}
      - {name: L2_B2_F, stream: 2, index: 2, bar: 2, end: front}
      - {name: L2_B2_R, stream: 2, index: 3, bar: 2, end: rear}
      - {name: L2_B3_F, stream: 2, index: 4, bar: 3, end: front}
      - {name: L2_B3_R, stream: 2, index: 5, bar: 3, end: rear}
      - {name: L2_B4_F, stream: 2, index: 6, bar: 4, end: front}
      - {name: L2_B4_R, stream: 2, index: 7, bar: 4, end: rear}
      - {name: L2_GAP, stream: 2, index: 8, end: gap}
  - lane: 3
    joint: {segment_y0_m: 7.50, bar_y_m: [0.45, 1.40, 2.35, 3.30]}
    channels:
      - {name: L3_B1_F, stream: 3, index: 0, bar: 1, end: front}
      - {name: L3_B1_R, stream: 3, index: 1, bar: 1, end: rear}
      - {name: L3_B2_F, stream: 3, index: 2, bar: 2, end: front}
      - {name: L3_B2_R, stream: 3, index: 3, bar: 2, end: rear}
      - {name: L3_B3_F, stream: 3, index: 4, bar: 3, end: front}
      - {name: L3_B3_R, stream: 3, index: 5, bar: 3, end: rear}
      - {name: L3_B4_F, stream: 3, index: 6, bar: 4, end: front}
      - {name: L3_B4_R, stream: 3, index: 7, bar: 4, end: rear}
      - {name: L3_GAP, stream: 3, index: 8, end: gap}
  - lane: 4
    joint: {segment_y0_m: 11.25, bar_y_m: [0.45, 1.40, 2.35, 3.30]}
    channels:
      - {name: L4_B1_F, stream: 4, index: 0, bar: 1, end: front}
      - {name: L4_B1_R, stream: 4, index: 1, bar: 1, end: rear}
      - {name: L4_B2_F, stream: 4, index: 2, bar: 2, end: front}
      - {name: L4_B2_R, stream: 4, index: 3, bar: 2, end: rear}
      - {name: L4_B3_F, stream: 4, index: 4, bar: 3, end: front}
      - {name: L4_B3_R, stream: 4, index: 5, bar: 3, end: rear}
      - {name: L4_B4_F, stream: 4, index: 6, bar: 4, end: front}
      - {name: L4_B4_R, stream: 4, index: 7, bar: 4, end: rear}
      - {name: L4_GAP, stream: 4, index: 8, end: gap}
