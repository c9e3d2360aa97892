# bench-4lane.yaml: the real-time target of wimd (docs/performance.md): four lanes of one
# carriageway over a joint with four support bars per lane segment (8 load cells + 1 gap
# sensor = 9 channels per lane) sampled at 10 kHz, busy motorway traffic (heavy vehicles in the
# slow lanes, cars in the fast ones). config/bench-4lane.yaml is its station configuration.
# Every key: docs/virtual-test-rig.md. Run: wim-sim stream bench-4lane.yaml --to 127.0.0.1:PORT
kind: traffic
seed: 4004
start_time: 2026-06-03T07:00:00Z
duration_s: 600
sample_rate_hz: 10000
frame_samples: 250          # samples per channel in one frame (25 ms at 10 kHz)
station: {id: SIM-4L, name: "virtual test rig, four-lane carriageway, four bars per segment"}
vehicle_dir: ../vehicles    # relative to this file
types: [motorcycle, car, car_trailer, van, bus, truck2, truck3, truck_trailer, semi5]
# four support bars, evenly spread over the 3.75 m segment (n_bars follows from bar_y_m)
joint: {bar_y_m: [0.45, 1.40, 2.35, 3.30]}
road: {class: A, coherence: isotropic, input_mode: each}
sensors: {noise_kn: 0.02, drift_kn_sqrt_h: 0.05, quant_kn: 0.001}
gap: {amplitude_mm: 4, period_s: 86400}
lanes:
  - lane: 1                 # slow lane: most of the heavy vehicles
    flow_veh_h: 800
    offset_m: {mean: 0.0, sd: 0.25}
    straddle_fraction: 0.01
    braking_fraction: 0.01
    mix:
      - {type: car, share: 0.40, speed_kmh: {mean: 100, sd: 12, min: 50, max: 140}}
      - {type: car_trailer, share: 0.03, speed_kmh: {mean: 90, sd: 8, min: 50, max: 110}}
      - {type: van, share: 0.10, speed_kmh: {mean: 95, sd: 12, min: 50, max: 130}}
      - {type: bus, share: 0.02, speed_kmh: {mean: 95, sd: 5, min: 60, max: 105}}
      - {type: truck2, share: 0.07, speed_kmh: {mean: 85, sd: 5, min: 50, max: 95}}
      - {type: truck3, share: 0.07, speed_kmh: {mean: 83, sd: 5, min: 50, max: 95}}
      - {type: truck_trailer, share: 0.07, speed_kmh: {mean: 83, sd: 5, min: 50, max: 95}}
      - {type: semi5, share: 0.24, speed_kmh: {mean: 84, sd: 4, min: 50, max: 95}}
  - lane: 2                 # trucks overtaking, cars
    flow_veh_h: 1000
    offset_m: {mean: 0.0, sd: 0.25}
    straddle_fraction: 0.01
    mix:
      - {type: car, share: 0.62, speed_kmh: {mean: 115, sd: 12, min: 60, max: 160}}
      - {type: motorcycle, share: 0.01, speed_kmh: {mean: 115, sd: 15, min: 60, max: 160}}
      - {type: van, share: 0.12, speed_kmh: {mean: 110, sd: 12, min: 60, max: 140}}
      - {type: bus, share: 0.03, speed_kmh: {mean: 100, sd: 3, min: 90, max: 105}}
      - {type: truck3, share: 0.04, speed_kmh: {mean: 88, sd: 3, min: 80, max: 95}}
      - {type: semi5, share: 0.18, speed_kmh: {mean: 88, sd: 3, min: 80, max: 95}}
  - lane: 3                 # cars and vans
    flow_veh_h: 1100
    offset_m: {mean: 0.05, sd: 0.25}
    straddle_fraction: 0.01
    mix:
      - {type: car, share: 0.85, speed_kmh: {mean: 130, sd: 14, min: 80, max: 180}}
      - {type: motorcycle, share: 0.02, speed_kmh: {mean: 130, sd: 20, min: 80, max: 180}}
      - {type: van, share: 0.12, speed_kmh: {mean: 120, sd: 12, min: 80, max: 150}}
      - {type: semi5, share: 0.01, speed_kmh: {mean: 89, sd: 3, min: 80, max: 95}}
  - lane: 4                 # fast lane: cars
    flow_veh_h: 900
    offset_m: {mean: 0.1, sd: 0.25}
    mix:
      - {type: car, share: 0.92, speed_kmh: {mean: 145, sd: 18, min: 90, max: 200}}
      - {type: motorcycle, share: 0.02, speed_kmh: {mean: 145, sd: 20, min: 90, max: 200}}
      - {type: van, share: 0.06, speed_kmh: {mean: 130, sd: 12, min: 90, max: 160}}
