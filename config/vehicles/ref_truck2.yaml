# ref_truck2: two-axle rigid reference truck at its calibration load (payload min = max), the
# 2-axle set of shared/reference/joint-wim-physics.md: axle loads 6.5 / 11.5 t, body 16 200 kg
# (5 700 kg empty sprung mass + 10 500 kg payload at the body's CG), pitch inertia 52 500 kg·m²,
# reference frequencies 1.40, 1.86, 9.1, 10.6 Hz. Planar model of seed 001.
name: ref_truck2
description: "2-axle rigid reference truck, 18 t, fixed payload"
model: planar
classes: {tls: Lkw, tls5: Lkw, fhwa: 5}   # FHWA 5: 2 axles, 6 tyres
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 1.4, rear_m: 2.0}
bodies:
  - name: chassis
    mass_kg: 5700
    pitch_inertia_kgm2: 52500
    payload: {min_kg: 10500, max_kg: 10500, x_m: 0.0}
axles:
  - x_m: 3.21                    # steer axle, single tyres
    mass_kg: 700
    suspension: {k_n_m: 500e3, d0_ns_m: 10e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 1750e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 875e3, per_side: 1, track_m: 2.05}
  - x_m: -1.79                   # drive axle, dual tyres
    mass_kg: 1100
    suspension: {k_n_m: 1300e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 3500e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 875e3, per_side: 2, track_m: 1.82,
           dual_spacing_m: 0.35}
