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
      id: "SIM-A9-L1-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.03679
      points:
        - {speed_kmh: 7.47928, factor: 1.01058}
        - {speed_kmh: 30.0055, factor: 1.00489}
        - {speed_kmh: 50.1061, factor: 1.02113}
        - {speed_kmh: 70.0606, factor: 1.0452}
        - {speed_kmh: 89.9014, factor: 1.0775}
        - {speed_kmh: 110.18, factor: 1.06659}
        - {speed_kmh: 129.833, factor: 1.06197}
      speed_points:
        - {speed_kmh: 4.99334, factor: 1.00133}
        - {speed_kmh: 10.0985, factor: 0.990274}
        - {speed_kmh: 29.9002, factor: 1.00335}
        - {speed_kmh: 49.2155, factor: 1.01596}
        - {speed_kmh: 68.7005, factor: 1.01895}
        - {speed_kmh: 88.1506, factor: 1.02102}
        - {speed_kmh: 108.028, factor: 1.0183}
        - {speed_kmh: 128.347, factor: 1.01293}
      speed_factor: 1.01027
      min_speed_kmh: 4.99044
      max_speed_kmh: 131.408
      max_load_kn: 104.522
      residual_rel: 0.07208
      steer_target_kn: 0
      heavy_offset: {factor: 0.999973, factor_per_kmh: -0.000528004, kn_per_kmh: 0.0808357, kn_per_kmh2: -5.94422e-05}
  - lane: 2
    modes:
      - {f_hz: 109.05, zeta: 0.01661}
      - {f_hz: 129.895, zeta: 0.02087}
      - {f_hz: 138.767, zeta: 0.02402}
      - {f_hz: 142.925, zeta: 0.02813}
      - {f_hz: 98.3237, zeta: 0.0118}
      - {f_hz: 277.329, zeta: 0.03225}
    calibration:
      id: "SIM-A9-L2-2026-06-01-ref"
      date: "2026-06-01"
      factor: 1.04222
      points:
        - {speed_kmh: 6.85662, factor: 1.00811}
        - {speed_kmh: 9.99824, factor: 1.0064}
        - {speed_kmh: 29.9733, factor: 1.00895}
        - {speed_kmh: 50.0534, factor: 1.02162}
        - {speed_kmh: 69.9126, factor: 1.03194}
        - {speed_kmh: 90.053, factor: 1.06768}
        - {speed_kmh: 109.988, factor: 1.09578}
        - {speed_kmh: 129.664, factor: 1.09627}
      speed_points:
        - {speed_kmh: 4.99784, factor: 1.00044}
        - {speed_kmh: 10.0918, factor: 0.990931}
        - {speed_kmh: 29.9777, factor: 1.00078}
        - {speed_kmh: 49.2884, factor: 1.01446}
        - {speed_kmh: 68.8218, factor: 1.01714}
        - {speed_kmh: 88.3785, factor: 1.01837}
        - {speed_kmh: 107.826, factor: 1.02019}
        - {speed_kmh: 128.279, factor: 1.01346}
      speed_factor: 1.00947
      min_speed_kmh: 4.99297
      max_speed_kmh: 131.066
      max_load_kn: 104.522
      residual_rel: 0.05887
      steer_target_kn: 0
      heavy_offset: {factor: 0.997633, factor_per_kmh: 0, kn_per_kmh: 0.036162, kn_per_kmh2: 0.000126383}
history:
  - date: "2026-12-13T06:25:59Z"
    tool: "wim-calibrate joint"
    summary: "hits.wcap: lane 1 5 modes from 44 decays, strongest 109.06 Hz zeta 0.0167; lane 2 6 modes from 37 decays, strongest 109.05 Hz zeta 0.0166;"
  - date: "2026-12-13T06:26:04Z"
    tool: "wim-calibrate reference"
    summary: "method area, reference.wcap: lane 1 piecewise 1.0368, speed 1.0103, residual 7.21 %, 160 passes, heavy term; lane 2 piecewise 1.0422, speed 1.0095, residual 5.89 %, 160 passes, heavy term;"
