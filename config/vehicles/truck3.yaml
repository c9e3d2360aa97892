# truck3: three-axle 6x4 rigid truck (Lkw), empty 12 t (6.0 / 3.0 / 3.0 t) to full 26 t
# (7.5 / 9.25 / 9.25 t; EU: 26 t gross for 3 axles with air suspension, 19 t tandem at
# 1.35 m). Body coordinates at the empty body's CG; payload point mass 2.12 m behind it, so
# that at full load the body is the 3-axle set of joint-wim-physics.md (23 300 kg, CG 3.24 m
# behind the front axle, 84 000 kg·m² about the loaded CG; see ref_truck3 for the tandem's
# independent axles and their spring split). Known limit of independent tandem axles on a
# rigid body: the split that is equal at full load is not equal empty (about 5.7 / 4.3 /
# 2.1 t), since nothing shares the load between them as a walking beam would.
name: truck3
description: "3-axle 6x4 rigid truck, 12 to 26 t"
model: planar
classes: {tls: Lkw, tls5: Lkw, fhwa: 6}   # FHWA 6: 3-axle single unit
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 1.45, rear_m: 1.9}
bodies:
  - name: chassis
    mass_kg: 9300                # empty sprung mass
    pitch_inertia_kgm2: 59000    # 84 000 at full load about the loaded CG
    payload: {min_kg: 0, max_kg: 14000, x_m: -2.117}
axles:
  - x_m: 1.968                   # steer axle, single tyres
    mass_kg: 700
    suspension: {k_n_m: 600e3, d0_ns_m: 10e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 1800e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 900e3, per_side: 1, track_m: 2.05}
  - x_m: -1.932                  # tandem (1.35 m), dual tyres
    mass_kg: 1000
    suspension: {k_n_m: 1230e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: &drive_tyre {k_n_m: 3600e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 900e3, per_side: 2,
                       track_m: 1.82, dual_spacing_m: 0.35}
  - x_m: -3.282
    mass_kg: 1000
    suspension: {k_n_m: 1770e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: *drive_tyre
