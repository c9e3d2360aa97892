# lib/sim/: the virtual test rig: vehicle, road, tyre-contact, joint and sensor models and
# the scenario engine that turns them into captures with ground truth.
wim_lib_sources += files(
  'contact.c',
  'joint.c',
  'rig.c',
  'rng.c',
  'road.c',
  'scenario.c',
  'sensor.c',
  'spectral.c',
  'truth.c',
  'vehicle.c',
  'vehicle17.c',
)
