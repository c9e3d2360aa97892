# truck2: two-axle rigid truck (Lkw), empty 7.5 t (4.5 / 3.0 t) to full 18 t (6.5 / 11.5 t, the
# EU limits: 18 t gross, 11.5 t drive axle). Body coordinates at the empty body's CG; the
# payload is a point mass 2.38 m behind it, so at full load the body (16 200 kg, CG 3.21 m
# behind the front axle, pitch inertia 52 500 kg·m² about the loaded CG) is the 2-axle set of
# joint-wim-physics.md (frequencies 1.40, 1.86, 9.1, 10.6 Hz; see ref_truck2).
name: truck2
description: "2-axle rigid truck, 7.5 to 18 t"
model: planar
classes: {tls: Lkw, tls5: Lkw, fhwa: 5}   # FHWA 5: 2 axles, 6 tyres
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 1.4, rear_m: 2.0}
bodies:
  - name: chassis
    mass_kg: 5700                # empty sprung mass
    pitch_inertia_kgm2: 31500    # 52 500 at full load about the loaded CG
    payload: {min_kg: 0, max_kg: 10500, x_m: -2.381}
axles:
  - x_m: 1.667                   # steer axle, single tyres
    mass_kg: 700
    suspension: {k_n_m: 500e3, d0_ns_m: 10e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 1750e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 875e3, per_side: 1, track_m: 2.05}
  - x_m: -3.333                  # drive axle, dual tyres; wheelbase 5.0 m
    mass_kg: 1100
    suspension: {k_n_m: 1300e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 3500e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 875e3, per_side: 2, track_m: 1.82,
           dual_spacing_m: 0.35}
