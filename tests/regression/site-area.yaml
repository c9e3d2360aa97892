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
      id: "SIM-A9-L1-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.02953
      points:
        - {speed_kmh: 10.0697, factor: 1.00062}
        - {speed_kmh: 30.4876, factor: 0.988749}
        - {speed_kmh: 49.7737, factor: 1.03329}
        - {speed_kmh: 69.5242, factor: 1.04889}
        - {speed_kmh: 88.9924, factor: 1.07608}
      speed_factor: 1.01074
      min_speed_kmh: 10.0239
      max_speed_kmh: 89.5454
      max_load_kn: 104.522
      residual_rel: 0.03759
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
      factor: 1.03075
      points:
        - {speed_kmh: 10.0683, factor: 1.00492}
        - {speed_kmh: 30.6024, factor: 0.986856}
        - {speed_kmh: 49.8269, factor: 1.0281}
        - {speed_kmh: 69.3864, factor: 1.03709}
        - {speed_kmh: 88.7647, factor: 1.09677}
      speed_factor: 1.01118
      min_speed_kmh: 10.036
      max_speed_kmh: 89.6926
      max_load_kn: 104.522
      residual_rel: 0.03886
      steer_target_kn: 0
history:
  - date: "2026-12-12T23:18:40Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-12T23:18:40Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0295, speed 1.0107, residual 3.76 %, 30 passes; lane 2 piecewise 1.0307, speed 1.0112, residual 3.89 %, 30 passes;"
