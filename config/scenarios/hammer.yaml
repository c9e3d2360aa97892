# hammer.yaml: a hammer campaign for the identification of each lane segment's response
# (wim-calibrate response): hits of an instrumented hammer at random places on the lamellae,
# short enough (0.5 ms) to excite the joint's modes up to 2 kHz, between slow passages with
# long quiet gaps (the campaign under a rolling closure). The hammer's log of its hits is
# written beside the capture.
# Run: wim-sim hits config/scenarios/hammer.yaml -o hammer.wcap
kind: hits
seed: 23
start_time: 2026-06-02T02:00:00Z
duration_s: 1300
sample_rate_hz: 5000
station: {id: SIM-A9, name: "virtual test rig, A9-like modular joint"}
vehicle_dir: ../vehicles
types: [car]
road: {class: A}
run_gap_s: 10
impulses: {per_lane: 120, force_kn: 20, duration_ms: 0.5, margin_m: 0.05}
lanes:
  - lane: 1
    mix:
      - {type: car, share: 1, speed_kmh: {dist: uniform, min: 20, max: 40}}
  - lane: 2
    mix:
      - {type: car, share: 1, speed_kmh: {dist: uniform, min: 20, max: 40}}
