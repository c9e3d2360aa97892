# traffic.yaml: ten minutes of mixed two-lane motorway traffic over the rig's joint.
# Every key is documented in docs/virtual-test-rig.md. Run: wim-sim traffic -o traffic.wcap
kind: traffic
seed: 42
start_time: 2026-06-01T06:00:00Z
duration_s: 600
sample_rate_hz: 5000
frame_samples: 250          # samples per channel in one frame (50 ms)
station: {id: SIM-A9, name: "virtual test rig, A9-like modular joint"}
vehicle_dir: ../vehicles    # relative to this file
types: [motorcycle, car, car_trailer, van, bus, truck2, truck3, truck_trailer, semi5]
road: {class: A, coherence: isotropic, input_mode: each}
sensors: {noise_kn: 0.02, drift_kn_sqrt_h: 0.05, quant_kn: 0.001}
gap: {amplitude_mm: 4, period_s: 86400}
lanes:
  - lane: 1                 # slow lane: most of the heavy vehicles
    flow_veh_h: 700
    offset_m: {mean: 0.0, sd: 0.25}
    straddle_fraction: 0.01
    braking_fraction: 0.01
    mix:
      - {type: car, share: 0.45, speed_kmh: {mean: 105, sd: 12, min: 50, max: 150}}
      - {type: motorcycle, share: 0.01, speed_kmh: {mean: 110, sd: 15, min: 50, max: 160}}
      - {type: car_trailer, share: 0.02, speed_kmh: {mean: 90, sd: 8, min: 50, max: 110}}
      - {type: van, share: 0.10, speed_kmh: {mean: 100, sd: 12, min: 50, max: 140}}
      - {type: bus, share: 0.02, speed_kmh: {mean: 95, sd: 5, min: 60, max: 105}}
      - {type: truck2, share: 0.07, speed_kmh: {mean: 85, sd: 5, min: 50, max: 95}}
      - {type: truck3, share: 0.07, speed_kmh: {mean: 83, sd: 5, min: 50, max: 95}}
      - {type: truck_trailer, share: 0.06, speed_kmh: {mean: 83, sd: 5, min: 50, max: 95}}
      - {type: semi5, share: 0.20, speed_kmh: {mean: 84, sd: 4, min: 50, max: 95}}
  - lane: 2                 # fast lane: cars and vans
    flow_veh_h: 900
    offset_m: {mean: 0.1, sd: 0.25}
    straddle_fraction: 0.01
    mix:
      - {type: car, share: 0.80, speed_kmh: {mean: 130, sd: 15, min: 80, max: 180}}
      - {type: motorcycle, share: 0.01, speed_kmh: {mean: 130, sd: 20, min: 80, max: 180}}
      - {type: van, share: 0.12, speed_kmh: {mean: 120, sd: 12, min: 80, max: 150}}
      - {type: semi5, share: 0.04, speed_kmh: {mean: 88, sd: 3, min: 80, max: 95}}
      - {type: bus, share: 0.03, speed_kmh: {mean: 100, sd: 3, min: 90, max: 105}}
