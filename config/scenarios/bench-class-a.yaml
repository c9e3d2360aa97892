# bench-class-a.yaml: the accuracy benchmark's traffic on a class A road (docs/accuracy.md,
# tools/accuracy-bench): two lanes of heavy-vehicle-rich mixed traffic with every class at
# speeds spread uniformly over 5-130 km/h (the joint must weigh at every speed), lateral
# offsets, a few lane straddlers. bench-class-b.yaml is the same traffic on a class B road.
# Every key: docs/virtual-test-rig.md. Run: wim-sim traffic bench-class-a.yaml -o a.wcap -t a.truth.jsonl
kind: traffic
seed: 3231
start_time: 2026-06-02T10:00:00Z
duration_s: 1500
sample_rate_hz: 5000
frame_samples: 250
station: {id: SIM-A9, name: "virtual test rig, A9-like modular joint"}
vehicle_dir: ../vehicles
types: [motorcycle, car, car_trailer, van, bus, truck2, truck3, truck_trailer, semi5]
road: {class: A, coherence: isotropic, input_mode: each}
sensors: {noise_kn: 0.02, drift_kn_sqrt_h: 0.05, quant_kn: 0.001}
gap: {amplitude_mm: 4, period_s: 86400}
lanes:
  - lane: 1
    flow_veh_h: 900
    min_gap_s: 1.0
    offset_m: {mean: 0.0, sd: 0.25}
    straddle_fraction: 0.02
    mix:
      - {type: car, share: 0.16, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: motorcycle, share: 0.02, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: car_trailer, share: 0.04, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: van, share: 0.10, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: bus, share: 0.06, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck2, share: 0.12, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck3, share: 0.12, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck_trailer, share: 0.12, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: semi5, share: 0.26, speed_kmh: {dist: uniform, min: 5, max: 130}}
  - lane: 2
    flow_veh_h: 700
    min_gap_s: 1.0
    offset_m: {mean: 0.1, sd: 0.25}
    straddle_fraction: 0.02
    mix:
      - {type: car, share: 0.30, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: motorcycle, share: 0.02, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: van, share: 0.12, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: bus, share: 0.06, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck2, share: 0.10, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck3, share: 0.10, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck_trailer, share: 0.10, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: semi5, share: 0.20, speed_kmh: {dist: uniform, min: 5, max: 130}}
