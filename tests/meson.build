# tests/: cmocka unit tests of lib/ (suite 'unit'), integration tests that run the real
# binaries (suite 'integration'), golden-output regression tests (suite 'regression'),
# brief fuzz runs (suite 'fuzz') and the formatting check (suite 'style').
cmocka_dep = dependency('cmocka')
unit_tests = [
  'stream',
  'yamldoc',
  'meta',
  'joint',
  'road',
  'spectral',
  'vehicle',
  'rig',
  'config',
  'classify',
  'pipeline',
  'calibrate',
  'accuracy',
]
foreach t : unit_tests
  exe = executable('test_' + t, 'unit/test_' + t + '.c',
    dependencies : [wim_dep, cmocka_dep, zlib_dep])
  test(t, exe, suite : 'unit', timeout : 120)
endforeach

subdir('fuzz')

# Accuracy regression: a seeded scenario end to end with its figures asserted within margins.
test('accuracy-regression', find_program('regression/accuracy.sh'),
  args : [wim_sim, wim_process, wim_accuracy, meson.project_source_root()],
  suite : 'regression', timeout : 240)

# Benchmarks: built, never run by meson test (they time, they do not check).
bench_joint = executable('bench_joint', 'bench/bench_joint.c', dependencies : [wim_dep])
# the dynamic-load floor per vehicle type and the spectral/time-domain agreement matrix
spectral_table = executable('spectral_table', 'bench/spectral_table.c', dependencies : [wim_dep])

clang_format = find_program('clang-format', required : false)
if clang_format.found()
  test('clang-format', find_program('check-format'),
    args : [meson.project_source_root()], suite : 'style')
endif

# integration: the binaries as a user runs them
test('wim-sim', find_program('integration/test_wim_sim.sh'),
  args : [wim_sim.full_path(), meson.project_source_root()],
  depends : [wim_sim], suite : 'integration', timeout : 180)
test('calibrate', find_program('integration/test_calibrate.sh'),
  args : [wim_sim.full_path(), wim_calibrate.full_path(), wim_process.full_path(),
    meson.project_source_root()],
  depends : [wim_sim, wim_calibrate, wim_process], suite : 'integration', timeout : 300)
