# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.061, zeta: 0.01659}
      - {f_hz: 129.871, zeta: 0.0211}
      - {f_hz: 138.681, zeta: 0.02362}
      - {f_hz: 98.0347, zeta: 0.01413}
      - {f_hz: 277.278, zeta: 0.03234}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 4.99334, factor: 1.00133}
        - {speed_kmh: 10.0985, factor: 0.990274}
        - {speed_kmh: 29.9002, factor: 1.00336}
        - {speed_kmh: 49.2155, factor: 1.01596}
        - {speed_kmh: 68.7005, factor: 1.01895}
        - {speed_kmh: 88.1548, factor: 1.02097}
        - {speed_kmh: 107.986, factor: 1.0187}
        - {speed_kmh: 128.291, factor: 1.01339}
      speed_factor: 1.01037
      min_speed_kmh: 4.99917
      max_speed_kmh: 131.473
      max_load_kn: 104.522
      residual_rel: 0.07186
      steer_target_kn: 0
  - lane: 2
    modes:
      - {f_hz: 109.05, zeta: 0.01661}
      - {f_hz: 129.893, zeta: 0.02083}
      - {f_hz: 138.767, zeta: 0.02402}
      - {f_hz: 142.916, zeta: 0.02766}
      - {f_hz: 98.2952, zeta: 0.0118}
      - {f_hz: 277.335, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 4.99784, factor: 1.00044}
        - {speed_kmh: 10.0918, factor: 0.990931}
        - {speed_kmh: 29.9777, factor: 1.00078}
        - {speed_kmh: 49.2884, factor: 1.01446}
        - {speed_kmh: 68.8218, factor: 1.01714}
        - {speed_kmh: 88.3829, factor: 1.01832}
        - {speed_kmh: 107.761, factor: 1.0208}
        - {speed_kmh: 128.225, factor: 1.01389}
      speed_factor: 1.0096
      min_speed_kmh: 4.99903
      max_speed_kmh: 131.088
      max_load_kn: 104.522
      residual_rel: 0.05841
      steer_target_kn: 0
history:
  - date: "2026-12-13T08:24:20Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 44 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T08:24:23Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0367, speed 1.0104, residual 7.19 %, 160 passes, heavy term; lane 2 piecewise 1.0419, speed 1.0096, residual 5.84 %, 160 passes, heavy term;"
