# ref_truck3: three-axle 6x4 reference truck at its calibration load (payload min = max), like
# seed 001's three-axle test truck and the 3-axle set of joint-wim-physics.md: 26 t, axle loads
# 7.5 / 9.25 / 9.25 t, body 23 300 kg (9 300 kg empty sprung + 14 000 kg payload at the CG),
# pitch inertia 84 000 kg·m², tandem at 1.335 ± 0.675 m behind the CG.
# Seed 001 models the tandem as two independent axles (5 DOF); the reference table's 9.6 Hz
# mode is the tramp of a walking beam, which independent axles do not have. The group's
# 2 000 kg and 40 kN·s/m are split equally; its 3 000 kN/m is split 1 230 / 1 770 kN/m so that
# the two tandem axles carry equal loads at rest, as the load-sharing linkage of a real tandem
# makes them do (a rigid body on three independent springs would load the front tandem axle
# about 2 t more than the rear one).
name: ref_truck3
description: "3-axle 6x4 reference truck, 26 t, fixed payload"
model: planar
classes: {tls: Lkw, tls5: Lkw, fhwa: 6}   # FHWA 6: 3-axle single unit
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 1.45, rear_m: 1.9}
bodies:
  - name: chassis
    mass_kg: 9300
    pitch_inertia_kgm2: 84000
    payload: {min_kg: 14000, max_kg: 14000, x_m: 0.0}
axles:
  - x_m: 3.24                    # steer axle, single tyres
    mass_kg: 700
    suspension: {k_n_m: 600e3, d0_ns_m: 10e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 1800e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 900e3, per_side: 1, track_m: 2.05}
  - x_m: -0.66                   # first drive axle of the tandem, dual tyres
    mass_kg: 1000
    suspension: {k_n_m: 1230e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 3600e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 900e3, per_side: 2, track_m: 1.82,
           dual_spacing_m: 0.35}
  - x_m: -2.01                   # second drive axle
    mass_kg: 1000
    suspension: {k_n_m: 1770e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 3600e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 900e3, per_side: 2, track_m: 1.82,
           dual_spacing_m: 0.35}
