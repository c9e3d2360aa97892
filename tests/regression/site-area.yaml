# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.061, zeta: 0.01665}
      - {f_hz: 129.894, zeta: 0.02104}
      - {f_hz: 138.684, zeta: 0.02522}
      - {f_hz: 98.0497, zeta: 0.01434}
      - {f_hz: 277.28, zeta: 0.03235}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.02921
      points: []
      speed_points:
        - {speed_kmh: 10.0524, factor: 0.994807}
        - {speed_kmh: 29.8961, factor: 1.00352}
        - {speed_kmh: 49.3084, factor: 1.01406}
        - {speed_kmh: 68.71, factor: 1.01881}
        - {speed_kmh: 88.0474, factor: 1.02223}
      speed_factor: 1.01068
      min_speed_kmh: 9.99076
      max_speed_kmh: 91.2409
      max_load_kn: 104.522
      residual_rel: 0.04246
      steer_target_kn: 0
  - lane: 2
    modes:
      - {f_hz: 109.05, zeta: 0.01661}
      - {f_hz: 129.895, zeta: 0.02083}
      - {f_hz: 138.767, zeta: 0.02402}
      - {f_hz: 142.925, zeta: 0.02874}
      - {f_hz: 98.3237, zeta: 0.0118}
      - {f_hz: 277.329, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.03044
      points: []
      speed_points:
        - {speed_kmh: 10.0608, factor: 0.993976}
        - {speed_kmh: 29.9008, factor: 1.00336}
        - {speed_kmh: 49.2673, factor: 1.0149}
        - {speed_kmh: 68.606, factor: 1.02039}
        - {speed_kmh: 87.7777, factor: 1.02539}
      speed_factor: 1.0116
      min_speed_kmh: 9.98507
      max_speed_kmh: 91.5452
      max_load_kn: 104.522
      residual_rel: 0.04601
      steer_target_kn: 0
history:
  - date: "2026-12-12T23:51:29Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 44 decays, strongest 109.06 Hz zeta 0.0167; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-12T23:51:30Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 factor 1.0292, speed 1.0107, residual 4.25 %, 30 passes; lane 2 factor 1.0304, speed 1.0116, residual 4.60 %, 30 passes;"
