# ref_semi5_part: the traffic's semi5 (semi5.yaml) as a reference combination at a known part
# load, 9 000 kg payload (22.7 t gross, a third of semi5's payload range): the second load of
# the reference runs, as ref_truck3_part (see there). Everything but the name, the description
# and the fixed payload is semi5.yaml's; keep them the same.
name: ref_semi5_part
description: "tractor + semi-trailer reference combination at a part load, 22.7 t, fixed payload"
model: planar
classes: {tls: Sattel-Kfz, tls5: LkwA, fhwa: 9}   # FHWA 9: 5-axle single trailer
baumgarte: {f_hz: 10, zeta: 0.5}
overhang: {front_m: 1.45, rear_m: 1.6}
bodies:
  - name: tractor
    mass_kg: 4500
    pitch_inertia_kgm2: 4604
  - name: trailer
    mass_kg: 5200
    pitch_inertia_kgm2: 80000
    payload: {min_kg: 9000, max_kg: 9000, x_m: -1.989}
couplings:
  - {body_a: 0, body_b: 1, x_a_m: -2.15, x_b_m: 4.56}   # fifth wheel / king pin
axles:
  - x_m: 0.5                     # steer axle, single tyres
    mass_kg: 700
    suspension: {k_n_m: 400e3, d0_ns_m: 10e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 1750e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 875e3, per_side: 1, track_m: 2.05}
  - x_m: -2.5                    # drive axle, dual tyres
    mass_kg: 1100
    suspension: {k_n_m: 1000e3, d0_ns_m: 20e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 3500e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 875e3, per_side: 2, track_m: 1.82,
           dual_spacing_m: 0.35}
  - body: 1                      # trailer tridem (1.31 m spacing), dual tyres
    x_m: -3.25
    mass_kg: 750
    suspension: &trailer_susp {k_n_m: 750e3, d0_ns_m: 15e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: &trailer_tyre {k_n_m: 3500e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 875e3, per_side: 2,
                         track_m: 1.82, dual_spacing_m: 0.35}
  - body: 1
    x_m: -4.56
    mass_kg: 750
    suspension: *trailer_susp
    tyre: *trailer_tyre
  - body: 1
    x_m: -5.87
    mass_kg: 750
    suspension: *trailer_susp
    tyre: *trailer_tyre
