# Site file: the joint's modes and the calibration identified at this site, per lane
# (written by wim-calibrate; docs/configuration.md, site_file). It overrides the lanes'
# own modes and calibration in the configuration that names it.
lanes:
  - lane: 1
    modes:
      - {f_hz: 109.062, zeta: 0.01662}
      - {f_hz: 129.885, zeta: 0.02101}
      - {f_hz: 138.684, zeta: 0.02536}
      - {f_hz: 98.0497, zeta: 0.01434}
      - {f_hz: 277.278, zeta: 0.03234}
    calibration:
      id: "SIM-A9-L1-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 9.96264, factor: 1.00376}
        - {speed_kmh: 30.1635, factor: 0.994667}
        - {speed_kmh: 49.2447, factor: 1.0154}
        - {speed_kmh: 68.7852, factor: 1.01768}
        - {speed_kmh: 88.0466, factor: 1.02221}
      speed_factor: 1.01074
      min_speed_kmh: 9.95455
      max_speed_kmh: 90.5601
      max_load_kn: 104.522
      residual_rel: 0.04287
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
      id: "SIM-A9-L2-2026-06-01-ref-factor1"
      date: "2026-06-01"
      factor: 1
      speed_points:
        - {speed_kmh: 9.95696, factor: 1.00432}
        - {speed_kmh: 30.264, factor: 0.991364}
        - {speed_kmh: 49.2759, factor: 1.01473}
        - {speed_kmh: 68.6191, factor: 1.02019}
        - {speed_kmh: 87.7831, factor: 1.0253}
      speed_factor: 1.01118
      min_speed_kmh: 9.96793
      max_speed_kmh: 90.9449
      max_load_kn: 104.522
      residual_rel: 0.04652
      steer_target_kn: 0
history:
  - date: "2026-12-12T23:27:58Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-12T23:27:59Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 factor 1.0293, speed 1.0107, residual 4.29 %, 30 passes; lane 2 factor 1.0305, speed 1.0112, residual 4.65 %, 30 passes;"
