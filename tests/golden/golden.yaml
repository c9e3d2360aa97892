# golden.yaml: the seeded scenario of the golden-output regression test (tests/golden/check.sh):
# one minute of two-lane mixed traffic with a straddler and a braking truck, so that the records
# exercise assembly, merging and flags. Changing it means regenerating golden.records.jsonl
# (tests/golden/check.sh ... --update).
kind: traffic
seed: 31415
start_time: 2026-06-04T07:00:00Z
duration_s: 60
sample_rate_hz: 5000
frame_samples: 250
station: {id: SIM-A9, name: "virtual test rig, A9-like modular joint"}
vehicle_dir: ../../config/vehicles
types: [motorcycle, car, car_trailer, van, bus, truck2, truck3, truck_trailer, semi5]
road: {class: A, coherence: isotropic, input_mode: each}
sensors: {noise_kn: 0.02, drift_kn_sqrt_h: 0.05, quant_kn: 0.001}
lanes:
  - lane: 1
    flow_veh_h: 1200
    offset_m: {mean: 0.0, sd: 0.25}
    straddle_fraction: 0.05
    braking_fraction: 0.1
    mix:
      - {type: car, share: 0.3}
      - {type: motorcycle, share: 0.05}
      - {type: car_trailer, share: 0.05}
      - {type: van, share: 0.1}
      - {type: bus, share: 0.05}
      - {type: truck2, share: 0.1}
      - {type: truck3, share: 0.1}
      - {type: truck_trailer, share: 0.1}
      - {type: semi5, share: 0.15}
  - lane: 2
    flow_veh_h: 900
    offset_m: {mean: 0.1, sd: 0.25}
    mix:
      - {type: car, share: 0.7}
      - {type: van, share: 0.15}
      - {type: semi5, share: 0.15}
