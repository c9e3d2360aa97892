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
      id: "SIM-A9-L1-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.03663
      points:
        - {speed_kmh: 5.00018, factor: 1.007}
        - {speed_kmh: 9.99904, factor: 1.00993}
        - {speed_kmh: 30.0126, factor: 1.00464}
        - {speed_kmh: 49.9027, factor: 1.02529}
        - {speed_kmh: 70.0615, factor: 1.04518}
        - {speed_kmh: 89.9045, factor: 1.07742}
        - {speed_kmh: 110.208, factor: 1.06628}
        - {speed_kmh: 129.888, factor: 1.06143}
      speed_points:
        - {speed_kmh: 4.99318, factor: 1.00137}
        - {speed_kmh: 10.0954, factor: 0.99058}
        - {speed_kmh: 29.8993, factor: 1.00339}
        - {speed_kmh: 49.212, factor: 1.01603}
        - {speed_kmh: 68.6999, factor: 1.01896}
        - {speed_kmh: 88.1506, factor: 1.02102}
        - {speed_kmh: 107.979, factor: 1.01877}
        - {speed_kmh: 128.291, factor: 1.01339}
      speed_factor: 1.01044
      min_speed_kmh: 4.9994
      max_speed_kmh: 131.474
      max_load_kn: 104.522
      residual_rel: 0.07185
      steer_target_kn: 0
      heavy_offset: {factor: 0.999103, factor_per_kmh: -0.000514418, kn_per_kmh: 0.0827493, kn_per_kmh2: -7.99649e-05}
  - lane: 2
    modes:
      - {f_hz: 109.046, zeta: 0.01661}
      - {f_hz: 129.885, zeta: 0.02083}
      - {f_hz: 138.767, zeta: 0.02402}
      - {f_hz: 142.916, zeta: 0.02803}
      - {f_hz: 98.3499, zeta: 0.0118}
      - {f_hz: 277.335, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.04197
      points:
        - {speed_kmh: 5.00025, factor: 1.00511}
        - {speed_kmh: 10.0005, factor: 1.00721}
        - {speed_kmh: 30.0191, factor: 1.00739}
        - {speed_kmh: 49.9012, factor: 1.02453}
        - {speed_kmh: 69.9119, factor: 1.03194}
        - {speed_kmh: 90.0454, factor: 1.0678}
        - {speed_kmh: 110.02, factor: 1.09546}
        - {speed_kmh: 129.667, factor: 1.09628}
      speed_points:
        - {speed_kmh: 4.99778, factor: 1.00045}
        - {speed_kmh: 10.0917, factor: 0.990935}
        - {speed_kmh: 29.9765, factor: 1.00082}
        - {speed_kmh: 49.2895, factor: 1.01444}
        - {speed_kmh: 68.8233, factor: 1.01712}
        - {speed_kmh: 88.3828, factor: 1.01832}
        - {speed_kmh: 107.751, factor: 1.0209}
        - {speed_kmh: 128.218, factor: 1.01395}
      speed_factor: 1.00962
      min_speed_kmh: 4.99893
      max_speed_kmh: 131.167
      max_load_kn: 104.522
      residual_rel: 0.05846
      steer_target_kn: 0
      heavy_offset: {factor: 0.997107, factor_per_kmh: 0, kn_per_kmh: 0.0383649, kn_per_kmh2: 0.000109823}
history:
  - date: "2026-12-13T09:46:16Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 43 decays, strongest 109.06 Hz zeta 0.0166; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T09:46:19Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0366, speed 1.0104, residual 7.19 %, 160 passes, heavy term; lane 2 piecewise 1.0420, speed 1.0096, residual 5.85 %, 160 passes, heavy term;"
