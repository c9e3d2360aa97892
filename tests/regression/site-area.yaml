# site-area.yaml of tools/accuracy-bench (--keep), copied for the accuracy regression test (accuracy.sh):
# the rig's identified modes and the area method's calibration.
# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.06, zeta: 0.01659}
      - {f_hz: 129.864, zeta: 0.02103}
      - {f_hz: 138.684, zeta: 0.02362}
      - {f_hz: 98.1046, zeta: 0.01454}
      - {f_hz: 277.284, zeta: 0.03233}
      - {f_hz: 292.051, zeta: 0.04315}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.03064
      points:
        - {speed_kmh: 10.0717, factor: 1.00043}
        - {speed_kmh: 30.5029, factor: 0.988301}
        - {speed_kmh: 49.6986, factor: 1.0369}
        - {speed_kmh: 69.4933, factor: 1.04988}
        - {speed_kmh: 89.1117, factor: 1.07768}
      speed_factor: 1.01084
      min_speed_kmh: 10.0258
      max_speed_kmh: 89.9274
      max_load_kn: 104.522
      residual_rel: 0.03987
      steer_target_kn: 0
  - lane: 2
    modes:
      - {f_hz: 109.045, zeta: 0.01659}
      - {f_hz: 129.911, zeta: 0.02085}
      - {f_hz: 138.738, zeta: 0.02415}
      - {f_hz: 143.249, zeta: 0.02813}
      - {f_hz: 98.2756, zeta: 0.0119}
      - {f_hz: 277.308, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.03286
      points:
        - {speed_kmh: 10.0758, factor: 1.00425}
        - {speed_kmh: 30.5804, factor: 0.987711}
        - {speed_kmh: 49.7771, factor: 1.03139}
        - {speed_kmh: 69.4219, factor: 1.03966}
        - {speed_kmh: 88.8068, factor: 1.10131}
      speed_factor: 1.01183
      min_speed_kmh: 10.0436
      max_speed_kmh: 89.7235
      max_load_kn: 104.522
      residual_rel: 0.04126
      steer_target_kn: 0
history:
  - date: "2026-12-12T22:56:31Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 6 modes from 41 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 36 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-12T22:56:32Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0306, speed 1.0108, residual 3.99 %, 30 passes; lane 2 piecewise 1.0329, speed 1.0118, residual 4.13 %, 30 passes;"
