# hits.yaml: isolated passages with long quiet gaps and hammer impulses on the lamellae, for
# the identification of each lane segment's modal frequencies and damping.
# Run: wim-sim hits -o hits.wcap
kind: hits
seed: 11
start_time: 2026-06-01T03:00:00Z
duration_s: 300
sample_rate_hz: 5000
station: {id: SIM-A9, name: "virtual test rig, A9-like modular joint"}
vehicle_dir: ../vehicles
types: [car, truck2, semi5]
road: {class: A}
run_gap_s: 12
impulses: {per_lane: 20, force_kn: 20, duration_ms: 2}
lanes:
  - lane: 1
    mix:
      - {type: car, share: 0.5, speed_kmh: {dist: uniform, min: 20, max: 130}}
      - {type: truck2, share: 0.3, speed_kmh: {dist: uniform, min: 20, max: 90}}
      - {type: semi5, share: 0.2, speed_kmh: {dist: uniform, min: 20, max: 90}}
  - lane: 2
    mix:
      - {type: car, share: 0.7, speed_kmh: {dist: uniform, min: 20, max: 130}}
      - {type: truck2, share: 0.3, speed_kmh: {dist: uniform, min: 20, max: 90}}
