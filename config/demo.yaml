# demo.yaml: what tools/demo runs: wimd on live traffic from the built-in virtual test rig,
# two lanes as the rig produces them (config/scenarios/traffic.yaml), the archive in a local
# file, DDS on loopback (config/cyclonedds.xml) and MQTT to a broker on 127.0.0.1.
# Relative paths are relative to this file's directory. Every key: docs/configuration.md.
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

sources:
  - name: rig
    kind: sim
    scenario: scenarios/traffic.yaml    # ten minutes of two-lane traffic ...
    rate: 1                             # ... in real time
    loop: true                          # and again, so the demo runs until stopped

outputs:
  dds:
    enabled: true
  mqtt:
    enabled: true
    host: 127.0.0.1
    port: 1883                          # tools/demo may rewrite this to a free port

archive:
  path: demo-archive.sqlite             # next to this file

logging:
  level: info
  target: stderr
