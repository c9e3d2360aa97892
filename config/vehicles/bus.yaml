# bus: 12 m two-axle coach (Bus), empty 12.5 t (4.6 / 7.9 t) to 18 t (7.1 / 10.9 t).
# Wheelbase 6.0 m, overhangs 2.7 / 3.3 m; air suspension (body bounce about 1.1 Hz);
# payload (passengers, luggage) a point mass 3.3 m behind the front axle.
name: bus
description: "2-axle coach, 12.5 to 18 t"
model: planar
classes: {tls: Bus, tls5: Bus, fhwa: 4}
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 2.7, rear_m: 3.3}
bodies:
  - name: body
    mass_kg: 10650
    pitch_inertia_kgm2: 120000
    payload: {min_kg: 0, max_kg: 5500, x_m: 0.531}
axles:
  - x_m: 3.831                   # front axle, single tyres
    mass_kg: 750
    suspension: {k_n_m: 350e3, d0_ns_m: 15e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 1800e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 900e3, per_side: 1, track_m: 2.05}
  - x_m: -2.169                  # drive axle, dual tyres
    mass_kg: 1100
    suspension: {k_n_m: 600e3, d0_ns_m: 25e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 3600e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 900e3, per_side: 2, track_m: 1.82,
           dual_spacing_m: 0.35}
