# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.061, zeta: 0.01666}
      - {f_hz: 129.885, zeta: 0.02106}
      - {f_hz: 138.681, zeta: 0.02459}
      - {f_hz: 98.0497, zeta: 0.01434}
      - {f_hz: 277.278, zeta: 0.03234}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.04258
      points:
        - {speed_kmh: 10.006, factor: 1.00587}
        - {speed_kmh: 29.993, factor: 1.00773}
        - {speed_kmh: 49.9858, factor: 1.03417}
        - {speed_kmh: 70.0623, factor: 1.04725}
        - {speed_kmh: 90.0613, factor: 1.0365}
        - {speed_kmh: 110.041, factor: 1.088}
        - {speed_kmh: 130.219, factor: 1.07851}
      speed_points:
        - {speed_kmh: 10.0706, factor: 0.993003}
        - {speed_kmh: 29.919, factor: 1.00276}
        - {speed_kmh: 49.2085, factor: 1.0161}
        - {speed_kmh: 68.5549, factor: 1.02113}
        - {speed_kmh: 88.3459, factor: 1.01875}
        - {speed_kmh: 108.147, factor: 1.01719}
        - {speed_kmh: 128.015, factor: 1.01562}
      speed_factor: 1.01208
      min_speed_kmh: 9.96958
      max_speed_kmh: 131.67
      max_load_kn: 104.522
      residual_rel: 0.05077
      steer_target_kn: 0
      heavy_offset: {factor: 0.986314, kn_per_kmh: 0.0747736, kn_per_kmh2: -0.000173295}
  - lane: 2
    modes:
      - {f_hz: 109.047, zeta: 0.01661}
      - {f_hz: 129.895, zeta: 0.02083}
      - {f_hz: 138.767, zeta: 0.02402}
      - {f_hz: 142.925, zeta: 0.02774}
      - {f_hz: 98.3237, zeta: 0.0118}
      - {f_hz: 277.329, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.04709
      points:
        - {speed_kmh: 10.0047, factor: 1.00668}
        - {speed_kmh: 29.9939, factor: 1.00931}
        - {speed_kmh: 50.0451, factor: 1.02312}
        - {speed_kmh: 70.0697, factor: 1.06808}
        - {speed_kmh: 90.15, factor: 1.04495}
        - {speed_kmh: 110.07, factor: 1.09784}
        - {speed_kmh: 130.014, factor: 1.07967}
      speed_points:
        - {speed_kmh: 10.0491, factor: 0.995127}
        - {speed_kmh: 29.9184, factor: 1.00277}
        - {speed_kmh: 49.2831, factor: 1.01461}
        - {speed_kmh: 68.3949, factor: 1.02353}
        - {speed_kmh: 88.2894, factor: 1.01946}
        - {speed_kmh: 108.004, factor: 1.01852}
        - {speed_kmh: 128.251, factor: 1.0138}
      speed_factor: 1.01254
      min_speed_kmh: 9.95394
      max_speed_kmh: 130.751
      max_load_kn: 104.522
      residual_rel: 0.04915
      steer_target_kn: 0
      heavy_offset: {factor: 0.979163, kn_per_kmh: 0.105551, kn_per_kmh2: -0.000345463}
history:
  - date: "2026-12-13T05:42:01Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0167; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T05:42:02Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0426, speed 1.0121, residual 5.08 %, 70 passes, heavy term; lane 2 piecewise 1.0471, speed 1.0125, residual 4.91 %, 70 passes, heavy term;"
