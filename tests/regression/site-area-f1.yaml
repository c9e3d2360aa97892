# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.058, zeta: 0.01667}
      - {f_hz: 129.894, zeta: 0.02108}
      - {f_hz: 138.681, zeta: 0.02459}
      - {f_hz: 98.0497, zeta: 0.01434}
      - {f_hz: 277.278, zeta: 0.03234}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 10.0974, factor: 0.990379}
        - {speed_kmh: 29.9343, factor: 1.00225}
        - {speed_kmh: 49.1654, factor: 1.017}
        - {speed_kmh: 68.6054, factor: 1.02037}
        - {speed_kmh: 88.2336, factor: 1.02005}
        - {speed_kmh: 107.996, factor: 1.01862}
        - {speed_kmh: 128.355, factor: 1.01285}
      speed_factor: 1.01164
      min_speed_kmh: 9.94323
      max_speed_kmh: 131.314
      max_load_kn: 104.522
      residual_rel: 0.07172
      steer_target_kn: 0
  - lane: 2
    modes:
      - {f_hz: 109.05, zeta: 0.01661}
      - {f_hz: 129.895, zeta: 0.02087}
      - {f_hz: 138.767, zeta: 0.02402}
      - {f_hz: 142.925, zeta: 0.02813}
      - {f_hz: 98.3237, zeta: 0.0118}
      - {f_hz: 277.329, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 10.0831, factor: 0.991765}
        - {speed_kmh: 29.9, factor: 1.00338}
        - {speed_kmh: 49.2699, factor: 1.01484}
        - {speed_kmh: 68.5556, factor: 1.0211}
        - {speed_kmh: 88.3702, factor: 1.01847}
        - {speed_kmh: 107.897, factor: 1.01957}
        - {speed_kmh: 128.235, factor: 1.01379}
      speed_factor: 1.01185
      min_speed_kmh: 9.95299
      max_speed_kmh: 130.372
      max_load_kn: 104.522
      residual_rel: 0.07355
      steer_target_kn: 0
history:
  - date: "2026-12-13T06:06:44Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 44 decays, strongest 109.06 Hz zeta 0.0167; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T06:06:47Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0438, speed 1.0116, residual 7.17 %, 140 passes, heavy term; lane 2 piecewise 1.0506, speed 1.0118, residual 7.36 %, 140 passes, heavy term;"
