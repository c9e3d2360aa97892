# wimd.example.yaml: every key of the wimd configuration, with its unit, range and default,
# for a two-lane station fed by a DAQ over UDP. docs/configuration.md describes each key in
# full. Absent keys and sections take their defaults; unknown keys are errors. Relative paths
# are relative to the directory of this file. Check a file with `wimd --check-config FILE`.

station:
  id: A9-BW402e                # required; letters, digits, '_', '-', '.' (MQTT topic level, record ids)
  name: "A9 bridge BW 402e, joint at the northern abutment"   # free text, default ""
  latitude_deg: 48.7052        # WGS84, -90..90, default 0
  longitude_deg: 11.4630       # WGS84, -180..180, default 0
  road: A9                     # free text, default ""
  direction: Munich            # direction of travel, free text, default ""

# The site file: per lane the modes and the calibration that wim-calibrate identified at this
# site; they override the lanes' own below. Must exist if given; default: none.
# site_file: site.yaml

# The joint's response per lane, from a hammer campaign (wim-calibrate response): with it the
# axles from processing.deconv_min_kmh on take the speed of the load centroid deconvolved from
# the bearings. Must exist if given; default: none.
# response_file: response.jsonl

# One entry per lane segment of the joint (1..8 lanes). Required.
lanes:
  - lane: 1                    # required, 1..8, unique; the slow lane
    joint:                     # geometry of the lane segment; absent keys: the rig's default joint
      n_lamellae: 3            # 2..4, default 3
      lamella_width_m: 0.16    # top width of a lamella in x, (0.01, 1) m, default 0.16
      gap_nominal_m: 0.040     # each gap at the nominal opening, [0, 0.2) m, default 0.040
      segment_length_m: 3.75   # lamella length across the lane, (0.5, 10) m, default 3.75
      segment_y0_m: 0.0        # y of the segment's left edge, m, default 0; segments must not overlap
      bar_y_m: [0.45, 1.875, 3.30]   # support bar positions along the lamellae, 2..4 bars, increasing
      bar_end_offset_m: 0.15   # bearing distance beyond the outer gap edges, [0, 1) m, default 0.15
      lamella_drop_mm: 2.0     # lamella tops below the pavement, ±50 mm, default 2
      direction: 1             # +1: traffic from the front (bridge) side to the rear, or -1; default 1
    modes:                     # identified modes of the segment (wim-calibrate joint); used by the area and seed001 methods
      - {f_hz: 98.4, zeta: 0.012}    # f_hz 1..20000 Hz, zeta 0..0.99
      - {f_hz: 131.0, zeta: 0.021}
      - {f_hz: 212.5, zeta: 0.034}
    calibration:
      id: 2026-06-01-ref       # which calibration this is (written into every record), default "uncalibrated"
      date: 2026-06-01         # ISO 8601 date, default ""
      factor: 1.0              # load factor at every speed if there are no points, 0.2..5, default 1
      points:                  # piecewise-linear factor over speed, ascending speed_kmh, at most 16
        - {speed_kmh: 60, factor: 1.012}     # speed_kmh 0..300, factor 0.2..5
        - {speed_kmh: 80, factor: 1.000}
        - {speed_kmh: 100, factor: 0.991}
      speed_factor: 1.0        # multiplies the measured speed, 0.5..2, default 1
      level_factor: 1.0        # multiplies the fitted load centroid's speed (from 55 km/h), 0.5..2, default 1
      min_speed_kmh: 30        # calibrated speed range, outside: OUT_OF_RANGE flag; 0..300, default 5
      max_speed_kmh: 130       # 1..300, default 200, above min_speed_kmh
      max_load_kn: 200         # calibrated axle load range, above: flag; 1..5000 kN, default 196.1 (20 t)
      residual_rel: 0.06       # relative standard deviation left after calibration, 0..1, default 0.10
      steer_target_kn: 63.0    # steer-axle drift tracking target (loaded 5-axle semis), 0..200 kN, 0 = off (default)
      # heavy vehicles (TLS Lkw, LkwA, Sattel-Kfz, Bus) instead of the factor over speed: per axle
      # load = (factor + factor_per_kmh * v) * uncalibrated load + kn_per_kmh * v + kn_per_kmh2 * v^2
      # (v held within min/max_speed_kmh); factor 0.5..2 (default 1, and within 0.5..2 over the speed
      # range), factor_per_kmh -0.005..0.005, kn_per_kmh -1..1, kn_per_kmh2 -0.01..0.01 (default 0),
      # at most 30 kN per axle in the speed range; default: none (wim-calibrate writes it)
      # heavy_offset: {factor: 0.993, factor_per_kmh: -0.000365, kn_per_kmh: 0.087, kn_per_kmh2: -0.000147}
    channels:                  # required: front and rear for every bar, at most one gap channel
      # name: unique, letters/digits/_-.; stream: DAQ stream id 0..4294967295; index: position in
      # the stream's frames 0..63, (stream, index) unique; bar: 1..n_bars (not for gap); end:
      # front|rear|gap; engineering value = raw * scale + offset (scale default 1, not 0; offset
      # default 0); range_kn: saturation at |value| >= range, force channels only, 1..1e5 kN, default 500
      - {name: L1_B1_F, stream: 1, index: 0, bar: 1, end: front, scale: 1.0, offset: 0.0, range_kn: 500}
      - {name: L1_B1_R, stream: 1, index: 1, bar: 1, end: rear, scale: 1.0, offset: 0.0, range_kn: 500}
      - {name: L1_B2_F, stream: 1, index: 2, bar: 2, end: front}
      - {name: L1_B2_R, stream: 1, index: 3, bar: 2, end: rear}
      - {name: L1_B3_F, stream: 1, index: 4, bar: 3, end: front}
      - {name: L1_B3_R, stream: 1, index: 5, bar: 3, end: rear}
      - {name: L1_GAP, stream: 1, index: 6, end: gap, scale: 1.0, offset: 0.0}   # mm
    neighbour_gap_m: 0.0       # lateral gap to the next segment, 0..5 m, default 0
  - lane: 2                    # the fast lane, next to lane 1
    joint: {segment_y0_m: 3.75}
    calibration: {id: 2026-06-01-ref, date: 2026-06-01, factor: 1.004}
    channels:
      - {name: L2_B1_F, stream: 2, index: 0, bar: 1, end: front}
      - {name: L2_B1_R, stream: 2, index: 1, bar: 1, end: rear}
      - {name: L2_B2_F, stream: 2, index: 2, bar: 2, end: front}
      - {name: L2_B2_R, stream: 2, index: 3, bar: 2, end: rear}
      - {name: L2_B3_F, stream: 2, index: 4, bar: 3, end: front}
      - {name: L2_B3_R, stream: 2, index: 5, bar: 3, end: rear}
      - {name: L2_GAP, stream: 2, index: 6, end: gap}

# The correction stage. All keys optional; the values shown are the defaults.
processing:
  method: area                 # area | seed001 | peak
  detect_on_kn: 0.8            # event starts above this on the lane sum, 0.01..1000 kN
  detect_off_kn: 0.4           # and ends below this, 0.005..1000 kN, not above detect_on_kn
  detect_sigma: 6              # ... or this many idle-noise standard deviations if higher, 0..100
  zero_tau_s: 1                # zero tracking time constant while idle, 0.1..86400 s
  pre_s: 0.2                   # context kept before an event, 0..5 s
  post_s: 0.3                  # and after it, 0..5 s, at least ringing_s
  max_event_s: 8               # longer events are cut (PARTIAL), 0.5..120 s
  ringing_s: 0.25              # joint ringing after an axle has left, 0..5 s
  max_axle_spacing_m: 10       # longest spacing within one vehicle, 5..30 m
  max_axle_gap_s: 10           # longest wait for a slow vehicle's next axle, 0.5..10 s
  speed_tolerance_rel: 0.05    # axle speeds of one vehicle may differ this much, 0.01..1
  offset_tolerance_m: 0.4      # lateral offsets of one vehicle's axles, 0.05..5 m
  straddle_window_s: 0.1       # axles on two lanes this close in time may be one vehicle, 0..2 s
  group_spacing_m: 2.0         # axles closer than this form a group, 0.5..5 m, below max_axle_spacing_m
  stuck_s: 5                   # no change while the lane is loaded: stuck channel, 0.1..3600 s
  noise_max_kn: 0.5            # idle noise above this: noisy channel, 0..100 kN
  gap_min_mm: 20               # plausible total gap opening, 0..2000 mm ...
  gap_max_mm: 400              # ... above gap_min_mm
  track_single_m: 2.05         # nominal track of single-tyre axles, 0.5..3.5 m
  track_dual_m: 1.82           # nominal track of dual-tyre axles (pair centres), 0.5..3.5 m
  ghost_max_kn: 3.0            # a lone axle lighter than this is a ghost suspect, 0..100 kN
  level_speed_max_kmh: 70      # slower axles: speed from the load centroid's passage, 0..300 km/h (0: off)
  level_blend_max_kmh: 100     # up to here: the centroid's and the moments' speeds together (>= the above)
  level_fit_min_kmh: 55        # from here the centroid is fitted, 0..300 km/h
  deconv_min_kmh: 90           # with response_file: from here the deconvolved centroid, 0..300 km/h (0: off)
  deconv_fmax_hz: 400          # the deconvolution's loads solved up to here, 100..100000 Hz

# Classification rule tables. The defaults (TLS 8+1 with its TLS 5+1 groups, FHWA 13; listed
# in docs/configuration.md) suit European motorway traffic; a table given here replaces the
# default one entirely (rules: first match wins). The keys, commented out:
# classification:
#   tls:
#     fallback: nk             # class when no rule matches (also sets the UNCLASSIFIED flag), default nk
#     rules:
#       - class: Sattel-Kfz    # required, at most 15 characters
#         axles: 5             # required: N or [min, max], 1..12
#         gvw_kn: [0, 5000]    # gross weight range, kN, default [0, 5000]
#         length_m: [0, 100]   # first to last axle, m, default [0, 100]
#         spacing_m: [[2.5, 4.4], [4.5, 12], [0.9, 2.2], [0.9, 2.2]]   # one range per spacing (fixed axle count)
#         coupling_min_m: 0    # some spacing behind the first at least this, m, 0 = no check (default)
#         coupling_max_absent_m: 0   # no spacing behind the first reaches this (rigid), m, 0 = no check
#   tls5:                      # TLS 8+1 -> TLS 5+1 for every class the tls rules can give (at most 12)
#     Krad: Pkw-group
#     Pkw: Pkw-group
#     Lfw: Pkw-group
#     PkwA: PkwA
#     Lkw: Lkw
#     LkwA: LkwA
#     Sattel-Kfz: LkwA
#     Bus: Bus
#     nk: nk
#   fhwa:
#     fallback: "0"            # FHWA classes are "0".."15"; 0 = not classified (default)
#     rules:
#       - {class: "9", axles: 5, spacing_m: [[2.5, 7], [0.9, 2.2], [2.2, 12], [0.9, 9]]}

# Weight limits for the overload flags; the values shown are the defaults (EU 96/53/EC in kN,
# t x 9.80665, the more permissive value where the directive depends on what axle data cannot
# see). A table given (groups, gross_kn) replaces the default one.
limits:
  single_axle_kn: 98.07        # 10 t, 1..1e4 kN
  drive_axle_kn: 112.78        # 11.5 t, the second axle of a vehicle when single, 1..1e4 kN
  tolerance_rel: 0.10          # flag only above limit x (1 + tolerance), 0..1
  groups:                      # axles 2..12; spacing_m: mean spacing range [min, max] m; limit_kn 1..1e4
    - {axles: 2, spacing_m: [0.0, 1.0], limit_kn: 112.78}   # tandem < 1.0 m: 11.5 t
    - {axles: 2, spacing_m: [1.0, 1.3], limit_kn: 156.91}   # 16 t
    - {axles: 2, spacing_m: [1.3, 1.8], limit_kn: 186.33}   # 19 t (air suspension; 18 t otherwise)
    - {axles: 2, spacing_m: [1.8, 2.5], limit_kn: 196.13}   # 20 t (trailer)
    - {axles: 3, spacing_m: [0.0, 1.3], limit_kn: 205.94}   # tridem <= 1.3 m: 21 t
    - {axles: 3, spacing_m: [1.3, 2.5], limit_kn: 235.36}   # 24 t
  gross_kn:                    # by number of axles 1..12, kN; absent or 0 = no limit
    2: 176.52                  # 18 t
    3: 254.97                  # 26 t (air suspension; 25 t otherwise)
    4: 313.81                  # 32 t (4-axle combinations: 36 t)
    5: 392.27                  # 40 t (44 t in combined transport)
    6: 392.27
    7: 392.27
    8: 392.27
    9: 392.27
    10: 392.27
    11: 392.27
    12: 392.27

# Where frames come from (at most 8 sources, names unique). Keys by kind:
#   all:  name (required), kind (required: udp | tcp | file | sim),
#         stall_s (no frame for this long: stalled, restarted; 0.1..3600 s, default 5),
#         queue_frames (queue to the processing thread, 8..65536, default 256)
#   udp:  address (bind address, IPv4/IPv6 literal, default 0.0.0.0), port (required, 1..65535),
#         allowed (source addresses accepted, at most 8 IP literals; empty: any)
#   tcp:  address (required, host to connect to), port (required), reconnect_min_s /
#         reconnect_max_s (back-off, 0.01..3600 s, defaults 1 / 30)
#   file: path (required, a capture file that must exist), rate (1 real time, 0 as fast as
#         possible, 0..1000, default 1), loop (start again at the end, default false)
#   sim:  scenario (required, a scenario file that must exist), rate, loop, seed (-1: the
#         scenario's, default -1)
sources:
  - name: daq
    kind: udp
    address: 0.0.0.0
    port: 5500
    allowed: [192.0.2.10]      # the DAQ (a documentation address here)
    stall_s: 5
    queue_frames: 256
  # - name: daq-tcp
  #   kind: tcp
  #   address: daq.example.net
  #   port: 5501
  #   reconnect_min_s: 1
  #   reconnect_max_s: 30

outputs:
  dds:                         # Cyclone DDS; CYCLONEDDS_URI selects the network configuration
    enabled: true              # default true
    domain_id: 0               # 0..232, default 0
    topic_prefix: wim_         # topics <prefix>Vehicle, <prefix>AxleEvent, <prefix>Health; letters, digits, '_'
    history_depth: 16          # keep-last depth, 1..10000, default 16
  mqtt:                        # a section written out enables MQTT unless enabled: false; absent: off
    enabled: true
    host: broker.example.net   # default 127.0.0.1
    port: 1883                 # 1..65535, default 1883 (8883 is usual with TLS)
    client_id: wimd-A9-BW402e  # default wimd-<station id>
    username: wimd             # optional
    password: change-me        # optional, needs username
    topic_prefix: wim          # topics <prefix>/<station>/<lane>/vehicle, <prefix>/<station>/status; default wim
    keepalive_s: 30            # 5..3600 s, default 30
    qos: 1                     # 0..2, default 1
    tls: false                 # default false; true needs ca_file
    # ca_file: /etc/wim/mqtt-ca.pem        # CA certificate(s), must exist
    # cert_file: /etc/wim/mqtt-client.pem  # client certificate, with key_file
    # key_file: /etc/wim/mqtt-client.key
    reconnect_min_s: 1         # back-off after a lost connection, 0.01..3600 s, default 1 ...
    reconnect_max_s: 60        # ... doubling up to this, default 60
    max_inflight: 20           # QoS 1/2 messages in flight, 1..65535, default 20

archive:                       # SQLite (WAL), one writer thread
  path: /var/lib/wimd/wimd.sqlite   # default wimd.sqlite (next to this file)
  retention_days: 365          # delete records older than this, 0..36600 days, 0 = keep forever; default 365
  max_size_mb: 20000           # delete the oldest records above this size, 0 = no limit (default)
  snippets: true               # keep the raw signal of every vehicle (compressed), default true
  batch_max: 64                # records per transaction, 1..100000, default 64
  batch_max_s: 0.002           # longest wait before a commit, 0.001..60 s, default 0.002

logging:
  level: info                  # err | warning | notice | info | debug, or 3..7 (syslog priority); default 6 (info)
  target: auto                 # auto (journal under systemd, else stderr) | journal | stderr; default auto

daemon:
  status_interval_s: 10        # systemd STATUS= and health publication, 0.1..3600 s, default 10
  watchdog_margin: 0.5         # pet the watchdog every margin x WatchdogSec, 0.05..0.95, default 0.5
  record_queue: 1024           # records queued to the sinks, 16..1048576, default 1024
