# truck_trailer: 3-axle rigid truck (as truck3) + 2-axle drawbar trailer with a turntable
# front axle (LkwA), empty 16.5 t to 40 t gross. The drawbar carries no vertical load, so the
# trailer is an uncoupled body; x_cg_m places its CG 9.78 m behind the truck body's CG (the
# trailer's front axle 4.0 m behind the truck's last axle, trailer wheelbase 5.0 m).
# FHWA: a straight truck with one trailer is a two-unit single-trailer vehicle; with 5 axles
# that is class 9 ("5-axle single trailers"), not 11/12, which are multi-trailer (three or more
# units) classes.
name: truck_trailer
description: "3-axle truck + 2-axle drawbar trailer, 16.5 to 40 t"
model: planar
classes: {tls: LkwA, tls5: LkwA, fhwa: 9}
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 1.45, rear_m: 1.5}
bodies:
  - name: truck
    mass_kg: 9300
    pitch_inertia_kgm2: 59000
    payload: {min_kg: 0, max_kg: 14000, x_m: -2.117}
  - name: trailer
    mass_kg: 3000
    pitch_inertia_kgm2: 15000
    x_cg_m: -9.782
    payload: {min_kg: 0, max_kg: 9500, x_m: 0.0}
axles:
  - x_m: 1.968                   # truck steer axle, single tyres
    mass_kg: 700
    suspension: {k_n_m: 600e3, d0_ns_m: 10e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 1800e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 900e3, per_side: 1, track_m: 2.05}
  - x_m: -1.932                  # truck tandem, dual tyres
    mass_kg: 1000
    suspension: {k_n_m: 1230e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: &dual {k_n_m: 3600e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 900e3, per_side: 2,
                 track_m: 1.82, dual_spacing_m: 0.35}
  - x_m: -3.282
    mass_kg: 1000
    suspension: {k_n_m: 1770e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: *dual
  - body: 1                      # trailer turntable axle
    x_m: 2.5
    mass_kg: 750
    suspension: &trailer_susp {k_n_m: 750e3, d0_ns_m: 15e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: &trailer_tyre {k_n_m: 3500e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 875e3, per_side: 2,
                         track_m: 1.82, dual_spacing_m: 0.35}
  - body: 1                      # trailer rear axle
    x_m: -2.5
    mass_kg: 750
    suspension: *trailer_susp
    tyre: *trailer_tyre
