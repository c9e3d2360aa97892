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
        - {speed_kmh: 10.0524, factor: 0.994807}
        - {speed_kmh: 29.896, factor: 1.00352}
        - {speed_kmh: 49.3084, factor: 1.01406}
        - {speed_kmh: 68.7101, factor: 1.01881}
        - {speed_kmh: 88.0475, factor: 1.02223}
      speed_factor: 1.01069
      min_speed_kmh: 9.95198
      max_speed_kmh: 90.6845
      max_load_kn: 104.522
      residual_rel: 0.04221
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
        - {speed_kmh: 10.0608, factor: 0.993976}
        - {speed_kmh: 29.9008, factor: 1.00336}
        - {speed_kmh: 49.2678, factor: 1.01489}
        - {speed_kmh: 68.606, factor: 1.02039}
        - {speed_kmh: 87.7757, factor: 1.02541}
      speed_factor: 1.01161
      min_speed_kmh: 9.95126
      max_speed_kmh: 91.0247
      max_load_kn: 104.522
      residual_rel: 0.04515
      steer_target_kn: 0
history:
  - date: "2026-12-13T01:51:45Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T01:51:46Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 factor 1.0292, speed 1.0107, residual 4.22 %, 30 passes; lane 2 factor 1.0297, speed 1.0116, residual 4.52 %, 30 passes;"
