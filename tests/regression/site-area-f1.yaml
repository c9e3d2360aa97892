# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.062, zeta: 0.01659}
      - {f_hz: 129.882, zeta: 0.02106}
      - {f_hz: 138.681, zeta: 0.02362}
      - {f_hz: 98.0347, zeta: 0.01413}
      - {f_hz: 277.278, zeta: 0.03234}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 4.99319, factor: 1.00136}
        - {speed_kmh: 10.0954, factor: 0.990578}
        - {speed_kmh: 29.8993, factor: 1.00339}
        - {speed_kmh: 49.2124, factor: 1.01602}
        - {speed_kmh: 68.7003, factor: 1.01895}
        - {speed_kmh: 88.1513, factor: 1.02101}
        - {speed_kmh: 107.981, factor: 1.01875}
        - {speed_kmh: 128.293, factor: 1.01337}
      level_points: []
      level_factor: 0.999137
      speed_factor: 1.01043
      min_speed_kmh: 4.99921
      max_speed_kmh: 131.473
      max_load_kn: 104.522
      residual_rel: 0.07154
      steer_target_kn: 0
  - lane: 2
    modes:
      - {f_hz: 109.046, zeta: 0.01661}
      - {f_hz: 129.885, zeta: 0.02083}
      - {f_hz: 138.767, zeta: 0.02402}
      - {f_hz: 142.916, zeta: 0.02803}
      - {f_hz: 98.3499, zeta: 0.0118}
      - {f_hz: 277.335, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 4.99779, factor: 1.00044}
        - {speed_kmh: 10.0918, factor: 0.990933}
        - {speed_kmh: 29.9766, factor: 1.00082}
        - {speed_kmh: 49.2897, factor: 1.01443}
        - {speed_kmh: 68.8237, factor: 1.01711}
        - {speed_kmh: 88.3836, factor: 1.01831}
        - {speed_kmh: 107.752, factor: 1.02089}
        - {speed_kmh: 128.221, factor: 1.01392}
      level_points: []
      level_factor: 0.999569
      speed_factor: 1.00961
      min_speed_kmh: 4.99887
      max_speed_kmh: 131.165
      max_load_kn: 104.522
      residual_rel: 0.05736
      steer_target_kn: 0
history:
  - date: "2026-12-13T16:57:22Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T16:57:29Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0364, speed 1.0104, residual 7.15 %, 160 passes, heavy term; lane 2 piecewise 1.0415, speed 1.0096, residual 5.74 %, 160 passes, heavy term;"
