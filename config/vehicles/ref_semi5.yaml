# ref_semi5: tractor (2 axles) + semi-trailer (tridem) at 40 t, payload fixed, like seed 001's
# test combination (Fig. 2) with the 5-axle set of joint-wim-physics.md: axle loads near
# 5.6 / 10.8 / 7.9 x 3 t, tractor 4 500 kg and 4 604 kg·m², trailer 31 450 kg (5 200 kg empty
# sprung + 26 250 kg payload at its CG) and 16 302 kg·m² (seed 001's estimates: pitch inertia
# hardly matters, the pitch motions stay at a few angle seconds), fifth wheel 2.15 m behind the
# tractor CG, trailer axles 1.8 / 2.9 / 4.0 m behind the trailer CG. The king pin sits 6.22 m
# ahead of the trailer CG: the 10 t king-pin load that the 40 t total and the axle loads imply.
# Coupling: seed 001 eq. 1, index reduction with Baumgarte stabilisation f_C = 10 Hz, ζ_C = 0.5.
name: ref_semi5
description: "tractor + semi-trailer reference combination, 40 t, fixed payload"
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
    pitch_inertia_kgm2: 16302
    payload: {min_kg: 26250, max_kg: 26250, x_m: 0.0}
couplings:
  - {body_a: 0, body_b: 1, x_a_m: -2.15, x_b_m: 6.22}   # fifth wheel / king pin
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
  - body: 1                      # trailer tridem, dual tyres
    x_m: -1.59
    mass_kg: 750
    suspension: &trailer_susp {k_n_m: 750e3, d0_ns_m: 15e3, pc_s_m: 1.0, pr_s_m: 2.0}
    tyre: &trailer_tyre {k_n_m: 3500e3, lag_s: 0.0008, radius_m: 0.535, k1_n_m: 875e3, per_side: 2,
                         track_m: 1.82, dual_spacing_m: 0.35}
  - body: 1
    x_m: -2.9
    mass_kg: 750
    suspension: *trailer_susp
    tyre: *trailer_tyre
  - body: 1
    x_m: -4.21
    mass_kg: 750
    suspension: *trailer_susp
    tyre: *trailer_tyre
