# van: light commercial van (Lfw, at most 3.5 t), 2 100 kg empty (1.2 / 0.9 t) to 3 500 kg
# (about 1.6 / 1.9 t), payload 2.6 m behind the front axle. Wheelbase 3.66 m, single tyres
# 235/65 R16C (r0 0.35 m, 250 kN/m).
name: van
description: "van up to 3.5 t"
model: planar
classes: {tls: Lfw, tls5: Pkw-group, fhwa: 3}   # FHWA 3: other 2-axle, 4-tyre single units
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 1.0, rear_m: 1.3}
bodies:
  - name: body
    mass_kg: 1830
    pitch_inertia_kgm2: 4100
    payload: {min_kg: 0, max_kg: 1400, x_m: -1.12}
axles:
  - x_m: 1.48
    mass_kg: 110
    suspension: {k_n_m: 70e3, d0_ns_m: 5000, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 500e3, lag_s: 0.0006, radius_m: 0.35, k1_n_m: 250e3, per_side: 1, track_m: 1.72}
  - x_m: -2.18
    mass_kg: 160
    suspension: {k_n_m: 90e3, d0_ns_m: 6000, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 500e3, lag_s: 0.0006, radius_m: 0.35, k1_n_m: 250e3, per_side: 1, track_m: 1.72}
