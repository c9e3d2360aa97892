# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.059, zeta: 0.01662}
      - {f_hz: 129.885, zeta: 0.02101}
      - {f_hz: 138.684, zeta: 0.02522}
      - {f_hz: 98.0497, zeta: 0.01434}
      - {f_hz: 277.278, zeta: 0.03234}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 10.0706, factor: 0.993003}
        - {speed_kmh: 29.9179, factor: 1.0028}
        - {speed_kmh: 49.2144, factor: 1.01598}
        - {speed_kmh: 68.5338, factor: 1.02145}
        - {speed_kmh: 88.3397, factor: 1.01882}
        - {speed_kmh: 108.081, factor: 1.01784}
        - {speed_kmh: 128.609, factor: 1.01125}
      speed_factor: 1.01159
      min_speed_kmh: 9.96949
      max_speed_kmh: 133.005
      max_load_kn: 104.522
      residual_rel: 0.05064
      steer_target_kn: 0
  - lane: 2
    modes:
      - {f_hz: 109.047, zeta: 0.01661}
      - {f_hz: 129.895, zeta: 0.02073}
      - {f_hz: 138.707, zeta: 0.02378}
      - {f_hz: 142.925, zeta: 0.02774}
      - {f_hz: 98.3237, zeta: 0.0118}
      - {f_hz: 277.329, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 10.0491, factor: 0.995126}
        - {speed_kmh: 29.9185, factor: 1.00277}
        - {speed_kmh: 49.2925, factor: 1.01442}
        - {speed_kmh: 68.3728, factor: 1.02386}
        - {speed_kmh: 88.0887, factor: 1.02178}
        - {speed_kmh: 107.76, factor: 1.02087}
        - {speed_kmh: 127.781, factor: 1.0175}
      speed_factor: 1.01376
      min_speed_kmh: 9.95379
      max_speed_kmh: 132.187
      max_load_kn: 104.522
      residual_rel: 0.04896
      steer_target_kn: 0
history:
  - date: "2026-12-13T03:41:16Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T03:41:18Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0422, speed 1.0116, residual 5.06 %, 70 passes; lane 2 piecewise 1.0467, speed 1.0138, residual 4.90 %, 70 passes;"
