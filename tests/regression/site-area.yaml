# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.055, zeta: 0.01658}
      - {f_hz: 129.885, zeta: 0.02101}
      - {f_hz: 138.681, zeta: 0.02459}
      - {f_hz: 98.0497, zeta: 0.01434}
      - {f_hz: 277.278, zeta: 0.03234}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.03665
      points:
        - {speed_kmh: 5.00019, factor: 1.00696}
        - {speed_kmh: 9.99901, factor: 1.00992}
        - {speed_kmh: 30.0124, factor: 1.00463}
        - {speed_kmh: 49.9012, factor: 1.02529}
        - {speed_kmh: 70.0605, factor: 1.0452}
        - {speed_kmh: 89.8985, factor: 1.07753}
        - {speed_kmh: 110.205, factor: 1.06624}
        - {speed_kmh: 129.874, factor: 1.06154}
      speed_points:
        - {speed_kmh: 4.99334, factor: 1.00133}
        - {speed_kmh: 10.0985, factor: 0.990274}
        - {speed_kmh: 29.9002, factor: 1.00335}
        - {speed_kmh: 49.2155, factor: 1.01596}
        - {speed_kmh: 68.7005, factor: 1.01895}
        - {speed_kmh: 88.1541, factor: 1.02098}
        - {speed_kmh: 107.983, factor: 1.01873}
        - {speed_kmh: 128.29, factor: 1.0134}
      speed_factor: 1.01037
      min_speed_kmh: 4.99917
      max_speed_kmh: 131.469
      max_load_kn: 104.522
      residual_rel: 0.07186
      steer_target_kn: 0
      heavy_offset: {factor: 0.999072, factor_per_kmh: -0.00051282, kn_per_kmh: 0.082665, kn_per_kmh2: -7.98254e-05}
  - lane: 2
    modes:
      - {f_hz: 109.054, zeta: 0.01661}
      - {f_hz: 129.895, zeta: 0.02083}
      - {f_hz: 138.707, zeta: 0.02378}
      - {f_hz: 142.925, zeta: 0.02874}
      - {f_hz: 98.3175, zeta: 0.0118}
      - {f_hz: 277.329, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.04191
      points:
        - {speed_kmh: 5.0003, factor: 1.0051}
        - {speed_kmh: 10.0005, factor: 1.00721}
        - {speed_kmh: 30.0185, factor: 1.00737}
        - {speed_kmh: 49.9018, factor: 1.02454}
        - {speed_kmh: 69.9126, factor: 1.03194}
        - {speed_kmh: 90.059, factor: 1.0676}
        - {speed_kmh: 110.023, factor: 1.09533}
        - {speed_kmh: 129.662, factor: 1.09619}
      speed_points:
        - {speed_kmh: 4.99784, factor: 1.00044}
        - {speed_kmh: 10.0918, factor: 0.990931}
        - {speed_kmh: 29.9777, factor: 1.00078}
        - {speed_kmh: 49.2884, factor: 1.01446}
        - {speed_kmh: 68.8218, factor: 1.01714}
        - {speed_kmh: 88.392, factor: 1.01822}
        - {speed_kmh: 107.761, factor: 1.0208}
        - {speed_kmh: 128.228, factor: 1.01387}
      speed_factor: 1.00958
      min_speed_kmh: 4.99903
      max_speed_kmh: 131.08
      max_load_kn: 104.522
      residual_rel: 0.0584
      steer_target_kn: 0
      heavy_offset: {factor: 0.997109, factor_per_kmh: 0, kn_per_kmh: 0.038293, kn_per_kmh2: 0.000110279}
history:
  - date: "2026-12-13T08:07:28Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T08:07:32Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0367, speed 1.0104, residual 7.19 %, 160 passes, heavy term; lane 2 piecewise 1.0419, speed 1.0096, residual 5.84 %, 160 passes, heavy term;"
