# truck3_17dof: the 30 t three-axle truck of seed 002 (Fig. 6, Table 3) as a 17-DOF spatial
# model: one body (vertical, lateral, pitch, yaw, roll) and six wheels (vertical, lateral).
# Table 3 gives the springs and dampers per side; this file gives vertical suspension and
# tyre stiffness and the vertical suspension damping for the whole axle (both sides, as every
# vehicle file does), so they are twice the table's values; lateral springs and dampers and
# the vertical tyre damping are per side, as in the table.
# Geometry: L1 = 3.1 m (front axle ahead of the CG), L2 = 0.4 m, L3 = 1.8 m (middle and rear
# axle behind it), b1 = 0.9 m (half track), b2 = 0, h1 = 0.8 m (CG above the upper lateral
# springs), h2 = 1.0 m (CG above the lower lateral springs; unused by translating wheels).
# "Mass of tires 0.0": each wheel carries half its axle set. Full length 7.78 m. Reference
# area 10.5 m² and height 1.5 m are aerodynamic data for the paper's wind loads (not used).
# The body mass includes the load (payload 0). Tyre radius and tyre count are not in Table 3:
# single front tyres, dual rear tyres, r0 = 0.535 m assumed.
name: truck3_17dof
description: "seed 002 three-axle truck, 17 DOF (Table 3)"
model: 17dof
classes: {tls: Lkw, tls5: Lkw, fhwa: 6}
overhang: {front_m: 1.3, rear_m: 1.58}
bodies:
  - name: body
    mass_kg: 26807
    pitch_inertia_kgm2: 10000
    roll_inertia_kgm2: 40000
    yaw_inertia_kgm2: 100000
    h1_m: 0.8
    h2_m: 1.0
axles:
  - x_m: 3.1
    mass_kg: 359.5
    suspension: {k_n_m: 2400e3, d0_ns_m: 10e3, lat_k_n_m: 1000e3, lat_c_ns_m: 5e3}
    tyre: {k_n_m: 4800e3, c_ns_m: 6e3, lat_k_n_m: 1210e3, lat_c_ns_m: 6e3, radius_m: 0.535,
           k1_n_m: 2400e3, per_side: 1, track_m: 1.8}
  - x_m: -0.4
    mass_kg: 595.5
    suspension: {k_n_m: 4800e3, d0_ns_m: 20e3, lat_k_n_m: 1600e3, lat_c_ns_m: 10e3}
    tyre: {k_n_m: 8800e3, c_ns_m: 12e3, lat_k_n_m: 2420e3, lat_c_ns_m: 12e3, radius_m: 0.535,
           k1_n_m: 2200e3, per_side: 2, track_m: 1.8, dual_spacing_m: 0.35}
  - x_m: -1.8
    mass_kg: 542.5
    suspension: {k_n_m: 4800e3, d0_ns_m: 20e3, lat_k_n_m: 1600e3, lat_c_ns_m: 10e3}
    tyre: {k_n_m: 8800e3, c_ns_m: 12e3, lat_k_n_m: 2420e3, lat_c_ns_m: 12e3, radius_m: 0.535,
           k1_n_m: 2200e3, per_side: 2, track_m: 1.8, dual_spacing_m: 0.35}
