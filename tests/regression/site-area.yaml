# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.062, zeta: 0.01662}
      - {f_hz: 129.885, zeta: 0.02102}
      - {f_hz: 138.684, zeta: 0.02522}
      - {f_hz: 98.0497, zeta: 0.01434}
      - {f_hz: 277.28, zeta: 0.03235}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.02895
      points: []
      speed_points:
        - {speed_kmh: 9.96831, factor: 1.00319}
        - {speed_kmh: 30.1341, factor: 0.995676}
        - {speed_kmh: 49.234, factor: 1.01563}
        - {speed_kmh: 68.7101, factor: 1.01881}
        - {speed_kmh: 88.0475, factor: 1.02223}
      speed_factor: 1.01111
      min_speed_kmh: 10.0094
      max_speed_kmh: 91.2408
      max_load_kn: 104.522
      residual_rel: 0.04288
      steer_target_kn: 0
  - lane: 2
    modes:
      - {f_hz: 109.05, zeta: 0.01661}
      - {f_hz: 129.895, zeta: 0.02073}
      - {f_hz: 138.767, zeta: 0.02402}
      - {f_hz: 142.925, zeta: 0.02821}
      - {f_hz: 98.3237, zeta: 0.0118}
      - {f_hz: 277.329, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.03044
      points: []
      speed_points:
        - {speed_kmh: 9.96527, factor: 1.00349}
        - {speed_kmh: 30.247, factor: 0.992031}
        - {speed_kmh: 49.2748, factor: 1.01476}
        - {speed_kmh: 68.6061, factor: 1.02039}
        - {speed_kmh: 87.7768, factor: 1.0254}
      speed_factor: 1.01121
      min_speed_kmh: 10.0176
      max_speed_kmh: 91.5467
      max_load_kn: 104.522
      residual_rel: 0.04651
      steer_target_kn: 0
history:
  - date: "2026-12-12T23:39:25Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-12T23:39:26Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 factor 1.0289, speed 1.0111, residual 4.29 %, 30 passes; lane 2 factor 1.0304, speed 1.0112, residual 4.65 %, 30 passes;"
