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
      id: "SIM-A9-L1-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.04254
      points:
        - {speed_kmh: 10.006, factor: 1.00587}
        - {speed_kmh: 29.993, factor: 1.00773}
        - {speed_kmh: 49.9858, factor: 1.03417}
        - {speed_kmh: 70.0623, factor: 1.04725}
        - {speed_kmh: 90.0616, factor: 1.03649}
        - {speed_kmh: 110.045, factor: 1.08789}
        - {speed_kmh: 130.224, factor: 1.07839}
      speed_points:
        - {speed_kmh: 10.0706, factor: 0.993003}
        - {speed_kmh: 29.919, factor: 1.00276}
        - {speed_kmh: 49.2085, factor: 1.0161}
        - {speed_kmh: 68.5549, factor: 1.02113}
        - {speed_kmh: 88.3465, factor: 1.01874}
        - {speed_kmh: 108.104, factor: 1.0176}
        - {speed_kmh: 127.932, factor: 1.01629}
      speed_factor: 1.01223
      min_speed_kmh: 9.96958
      max_speed_kmh: 131.648
      max_load_kn: 104.522
      residual_rel: 0.05077
      steer_target_kn: 0
      heavy_offset: {factor: 0.986282, kn_per_kmh: 0.074936, kn_per_kmh2: -0.000175133}
  - lane: 2
    modes:
      - {f_hz: 109.047, zeta: 0.01661}
      - {f_hz: 129.895, zeta: 0.02073}
      - {f_hz: 138.707, zeta: 0.02378}
      - {f_hz: 142.925, zeta: 0.02774}
      - {f_hz: 98.3237, zeta: 0.0118}
      - {f_hz: 277.329, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.04701
      points:
        - {speed_kmh: 10.0047, factor: 1.00668}
        - {speed_kmh: 29.9939, factor: 1.00931}
        - {speed_kmh: 50.0451, factor: 1.02312}
        - {speed_kmh: 70.0697, factor: 1.06808}
        - {speed_kmh: 90.1507, factor: 1.04494}
        - {speed_kmh: 110.095, factor: 1.09752}
        - {speed_kmh: 130.036, factor: 1.0794}
      speed_points:
        - {speed_kmh: 10.0491, factor: 0.995127}
        - {speed_kmh: 29.9185, factor: 1.00277}
        - {speed_kmh: 49.2831, factor: 1.01461}
        - {speed_kmh: 68.3948, factor: 1.02353}
        - {speed_kmh: 88.2894, factor: 1.01946}
        - {speed_kmh: 107.959, factor: 1.01895}
        - {speed_kmh: 128.185, factor: 1.01434}
      speed_factor: 1.01268
      min_speed_kmh: 9.95394
      max_speed_kmh: 130.715
      max_load_kn: 104.522
      residual_rel: 0.04914
      steer_target_kn: 0
      heavy_offset: {factor: 0.979139, kn_per_kmh: 0.105774, kn_per_kmh2: -0.000348711}
history:
  - date: "2026-12-13T04:41:53Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T04:41:54Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0425, speed 1.0122, residual 5.08 %, 70 passes, heavy term; lane 2 piecewise 1.0470, speed 1.0127, residual 4.91 %, 70 passes, heavy term;"
