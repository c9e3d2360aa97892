# car: compact passenger car (Pkw), 1 300 kg empty (0.78 / 0.52 t) plus 0 to 450 kg of
# occupants and luggage 1.4 m behind the front axle. Wheelbase 2.64 m, track 1.55 m, tyres
# 205/55 R16 (r0 0.31 m, 200 kN/m); body bounce about 1.2 Hz front, 1.4 Hz rear, damping
# ratio about 0.3.
name: car
description: "passenger car, 1.3 to 1.75 t"
model: planar
classes: {tls: Pkw, tls5: Pkw-group, fhwa: 2}
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 0.85, rear_m: 0.75}
bodies:
  - name: body
    mass_kg: 1150
    pitch_inertia_kgm2: 1650
    payload: {min_kg: 0, max_kg: 450, x_m: -0.367}
axles:
  - x_m: 1.033
    mass_kg: 80
    suspension: {k_n_m: 40e3, d0_ns_m: 3200, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 400e3, lag_s: 0.0006, radius_m: 0.31, k1_n_m: 200e3, per_side: 1, track_m: 1.55}
  - x_m: -1.607
    mass_kg: 70
    suspension: {k_n_m: 36e3, d0_ns_m: 2400, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 400e3, lag_s: 0.0006, radius_m: 0.31, k1_n_m: 200e3, per_side: 1, track_m: 1.55}
