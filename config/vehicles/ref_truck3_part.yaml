# ref_truck3_part: the traffic's truck3 (truck3.yaml) as a reference truck at a known part load,
# 5 000 kg payload (17 t gross, a third of truck3's payload range). Reference runs at a second
# load separate the heavy-vehicle term's two parts (docs/calibration.md): a factor on the
# measured load, which follows the load (the lamellae deflecting under the tyre), and an offset
# in kN per axle, which does not (the tyre dropping into the joint). With loaded trucks only,
# the two cannot be told apart. Everything but the name, the description and the fixed payload
# is truck3.yaml's; keep them the same.
name: ref_truck3_part
description: "3-axle 6x4 reference truck at a part load, 17 t, fixed payload"
model: planar
classes: {tls: Lkw, tls5: Lkw, fhwa: 6}   # FHWA 6: 3-axle single unit
baumgarte: {f_hz: 10, zeta: 0.5}          # seed 001 (unused: no coupling)
overhang: {front_m: 1.45, rear_m: 1.9}
bodies:
  - name: chassis
    mass_kg: 9300                # empty sprung mass
    pitch_inertia_kgm2: 59000    # 84 000 at full load about the loaded CG
    payload: {min_kg: 5000, max_kg: 5000, x_m: -2.117}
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
