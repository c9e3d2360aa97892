# motorcycle: touring motorcycle (Krad), 220 kg plus a rider (75 kg) and a passenger or
# luggage (up to 180 kg in all). One wheel per axle: track 0, so the "left" and "right" wheel
# loads of the planar model are the two halves of the same tyre's load.
name: motorcycle
description: "motorcycle with rider, 295 to 400 kg"
model: planar
classes: {tls: Krad, tls5: Pkw-group, fhwa: 1}
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 0.3, rear_m: 0.25}
bodies:
  - name: frame
    mass_kg: 180
    pitch_inertia_kgm2: 45
    payload: {min_kg: 75, max_kg: 180, x_m: -0.2}
axles:
  - x_m: 0.754                   # 120/70 ZR17
    mass_kg: 18
    suspension: {k_n_m: 14e3, d0_ns_m: 1000, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 150e3, lag_s: 0.0006, radius_m: 0.30, k1_n_m: 150e3, per_side: 1, track_m: 0}
  - x_m: -0.696                  # 180/55 ZR17; wheelbase 1.45 m
    mass_kg: 22
    suspension: {k_n_m: 18e3, d0_ns_m: 1200, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 170e3, lag_s: 0.0006, radius_m: 0.31, k1_n_m: 170e3, per_side: 1, track_m: 0}
