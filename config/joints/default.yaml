# Default lane segment of the virtual test rig's expansion joint (lib/sim/joint.c,
# wim_joint_params_default(), which explains the tuning). Vertical modes 98–986 Hz, first
# lamella bending ≈ 98 Hz, modal damping 1–6 %. Absent keys take these same defaults.

# --- geometry (same keys as the capture metadata's "joint" object) ---
n_lamellae: 3            # lamellae across the gap (each carries 5 nodal masses)
lamella_width_m: 0.16    # top width in x: box girder about twice the usual width
gap_nominal_m: 0.040     # each of the n_lamellae + 1 gaps at the nominal opening
segment_length_m: 3.75   # lamella length across the lane (y), one lane segment
segment_y0_m: 0.0        # y of the segment's left edge in road coordinates
bar_y_m: [0.45, 1.875, 3.30]  # support bar positions along the lamellae (2..4 bars)
bar_end_offset_m: 0.15   # bearing distance beyond the outer gap edges (x)
lamella_drop_mm: 2.0     # lamella tops below the pavement
direction: 1             # +1: traffic from the front (bridge) side to the rear

# --- lamella ---
lamella_mass_kg_m: 55.0  # steel box girder 160 x 100 x 10 mm with diamond top plates
lamella_ei_nm2: 5.0e5    # effective bending stiffness: puts the first bending mode at 98 Hz
lamella_zeta: 0.01       # structural damping ratio at the first bending mode (stiffness-prop.)

# --- support bars (rigid: hub and pitch) ---
bar_mass_kg: 45.0        # one support bar, 0.94 m between its bearings
bar_pitch_inertia_kgm2: 3.3   # about its lateral axis through the CG (uniform bar m*l^2/12)

# --- rubber mounts (linear spring + damper) ---
mount_lb_k_n_m: 6.0e7    # lamella/bar elastomer, each crossing (60 kN/mm)
mount_lb_c_ns_m: 4.0e3   # its damper: lamella-on-mount modes 1.7-3.4 %
mount_bb_k_n_m: 2.75e8   # bar/bridge: front sliding bearing with load cell (275 kN/mm)
mount_bb_c_ns_m: 4.0e3   # its damper: bar modes 5-6 %
mount_br_k_n_m: 2.75e8   # bar/road: rear sliding bearing with load cell
mount_br_c_ns_m: 4.0e3   # its damper

gravity_m_s2: 9.81       # for the dead-weight preload of the load cells
