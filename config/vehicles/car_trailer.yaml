# car_trailer: estate car + one-axle light trailer on a ball hitch (PkwA). The hitch is a
# coupling (both bodies' points move together vertically), 1.0 m behind the car's rear axle;
# the trailer's CG is 1.9 m behind the hitch and 0.5 m ahead of its axle, so the hitch
# carries about 40 kg empty and 75 kg full. Car 1 450 kg empty, trailer 250 to 750 kg.
# FHWA 2: passenger cars including those pulling light trailers.
name: car_trailer
description: "car + one-axle trailer"
model: planar
classes: {tls: PkwA, tls5: PkwA, fhwa: 2}
baumgarte: {f_hz: 10, zeta: 0.5}
overhang: {front_m: 0.9, rear_m: 1.2}
bodies:
  - name: car
    mass_kg: 1300
    pitch_inertia_kgm2: 2000
    payload: {min_kg: 0, max_kg: 450, x_m: -0.4}
  - name: trailer
    mass_kg: 200
    pitch_inertia_kgm2: 130
    payload: {min_kg: 0, max_kg: 500, x_m: -0.35}
couplings:
  - {body_a: 0, body_b: 1, x_a_m: -2.75, x_b_m: 1.9}   # hitch ball
axles:
  - x_m: 1.05
    mass_kg: 85
    suspension: {k_n_m: 45e3, d0_ns_m: 3500, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 420e3, lag_s: 0.0006, radius_m: 0.32, k1_n_m: 210e3, per_side: 1, track_m: 1.58}
  - x_m: -1.75
    mass_kg: 75
    suspension: {k_n_m: 45e3, d0_ns_m: 3000, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 420e3, lag_s: 0.0006, radius_m: 0.32, k1_n_m: 210e3, per_side: 1, track_m: 1.58}
  - body: 1
    x_m: -0.5
    mass_kg: 50
    suspension: {k_n_m: 50e3, d0_ns_m: 1500, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: {k_n_m: 360e3, lag_s: 0.0006, radius_m: 0.28, k1_n_m: 180e3, per_side: 1, track_m: 1.5}
