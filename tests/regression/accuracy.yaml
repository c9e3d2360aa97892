# accuracy.yaml: the seeded scenario of the accuracy regression test (accuracy.sh): two
# minutes of two-lane, heavy-vehicle-rich traffic at speeds uniform over 5-130 km/h on a
# class A road, short enough for the ASan build. Changing it changes the asserted figures.
kind: traffic
seed: 2718
start_time: 2026-06-03T08:00:00Z
duration_s: 150
sample_rate_hz: 5000
frame_samples: 250
station: {id: SIM-A9, name: "virtual test rig, A9-like modular joint"}
vehicle_dir: ../../config/vehicles
types: [car, van, bus, truck2, truck3, truck_trailer, semi5]
road: {class: A, coherence: isotropic, input_mode: each}
sensors: {noise_kn: 0.02, drift_kn_sqrt_h: 0.05, quant_kn: 0.001}
gap: {amplitude_mm: 4, period_s: 86400}
lanes:
  - lane: 1
    flow_veh_h: 900
    min_gap_s: 1.0
    offset_m: {mean: 0.0, sd: 0.25}
    mix:
      - {type: car, share: 0.2, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: van, share: 0.1, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: bus, share: 0.1, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck2, share: 0.1, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck3, share: 0.15, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck_trailer, share: 0.1, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: semi5, share: 0.25, speed_kmh: {dist: uniform, min: 5, max: 130}}
  - lane: 2
    flow_veh_h: 700
    min_gap_s: 1.0
    offset_m: {mean: 0.1, sd: 0.25}
    mix:
      - {type: car, share: 0.4, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: van, share: 0.1, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: truck3, share: 0.2, speed_kmh: {dist: uniform, min: 5, max: 130}}
      - {type: semi5, share: 0.3, speed_kmh: {dist: uniform, min: 5, max: 130}}
