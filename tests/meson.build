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
  'spectral_joint',
  'vehicle',
  'rig',
  'config',
  'classify',
  'pipeline',
  'calibrate',
  'accuracy',
  'response',
]
# -Dslow_tests=false (the sanitizer build of tools/run-tests) skips the longer physics checks,
# which exercise no code path the others do not
foreach t : unit_tests
  exe = executable('test_' + t, 'unit/test_' + t + '.c',
    dependencies : [wim_dep, cmocka_dep, zlib_dep],
    c_args : ['-DWIM_SLOW_TESTS=' + (get_option('slow_tests') ? '1' : '0')])
  test(t, exe, suite : 'unit', timeout : 120)
endforeach

# Tests of daemon/ (threads, SQLite, real files), built with the daemon. Each helper appends
# its tests to daemon_unit_tests (sorted); test_<name>_exe is kept for integration tests.
if get_option('daemon').allowed()
  daemon_unit_tests = [
    'archive',
    'queue',
    'sources',
  ]
  foreach t : daemon_unit_tests
    exe = executable('test_' + t, 'unit/test_' + t + '.c',
      dependencies : [wimd_dep, cmocka_dep])
    test(t, exe, suite : 'unit', timeout : 120)
    set_variable('test_' + t + '_exe', exe)
  endforeach

  test('query', find_program('integration/test_query.sh'),
    args : [wim_query_exe, test_archive_exe],
    suite : 'integration', timeout : 60)
endif

subdir('fuzz')

# Accuracy regression: a seeded scenario end to end with its figures asserted within margins.
test('accuracy-regression', find_program('regression/accuracy.sh'),
  args : [wim_sim, wim_process, wim_accuracy, meson.project_source_root()],
  suite : 'regression', timeout : 240)

# Benchmarks: built, never run by meson test (they time, they do not check).
bench_joint = executable('bench_joint', 'bench/bench_joint.c', dependencies : [wim_dep])
# the dynamic-load floor per vehicle type and the spectral/time-domain agreement matrix
spectral_table = executable('spectral_table', 'bench/spectral_table.c', dependencies : [wim_dep])
# how well a linear model driven by the applied lamella loads explains the bearing sums
joint_model_fit = executable('joint_model_fit', 'bench/joint_model_fit.c', dependencies : [wim_dep, lapacke_dep])

clang_format = find_program('clang-format', required : false)
if clang_format.found()
  test('clang-format', find_program('check-format'),
    args : [meson.project_source_root()], suite : 'style')
endif

# integration tests: the real wimd with a real mosquitto, real DDS participants and real SQLite
# files, each in its own temporary directory and bounded in time
if is_variable('wimd')
  python3 = find_program('python3')
  integration_deps = [wimd, wim_sim]
  foreach v : ['wim_listen', 'wim_process']
    if is_variable(v)
      integration_deps += get_variable(v)
    endif
  endforeach
  integration_tests = [
    # name, script, extra argument, timeout (s)
    ['wimd-config', 'wimd_config.py', [], 60],
    ['wimd-unit', 'wimd_unit.py', [], 60],
    ['wimd-e2e-file', 'wimd_e2e.py', ['file'], 180],
    ['wimd-e2e-udp', 'wimd_e2e.py', ['udp'], 180],
    ['wimd-reload', 'wimd_reload.py', [], 180],
    ['wimd-broker-later', 'wimd_broker_later.py', [], 180],
    ['wimd-stall', 'wimd_stall.py', [], 180],
    ['wimd-stop', 'wimd_stop.py', [], 180],
    ['wimd-fault', 'wimd_fault.py', [], 180],
    ['wimd-demo', 'wimd_demo.py', [], 240],
  ]
  foreach t : integration_tests
    test(t[0], python3,
      args : [files('integration' / t[1]), meson.project_build_root(), meson.project_source_root()] + t[2],
      env : ['PYTHONDONTWRITEBYTECODE=1', 'PYTHONUNBUFFERED=1'],
      depends : integration_deps,
      suite : 'integration', timeout : t[3])
  endforeach
endif

# Integration tests of the publishers (DDS, MQTT): real Cyclone DDS participants on loopback
# (config/cyclonedds.xml) and a real mosquitto on 127.0.0.1; each bounded and cleaning up its
# own processes. log_stub.c stands in for daemon/log.c so that the sinks link on their own.
if have_dds and mosquitto_dep.found()
  pubsub_test_sources = ['integration/test_records.c', 'integration/log_stub.c']
  dds_pub = executable('dds_pub', 'integration/dds_pub.c', pubsub_test_sources,
    files('../daemon/sink_dds.c'),
    include_directories : wimd_inc,
    dependencies : wimd_deps)
  mqtt_pub = executable('mqtt_pub', 'integration/mqtt_pub.c', pubsub_test_sources,
    files('../daemon/sink_mqtt.c'),
    include_directories : wimd_inc,
    dependencies : wimd_deps)
  dds_env = ['CYCLONEDDS_URI=file://' + meson.project_source_root() / 'config' / 'cyclonedds.xml']
  test('dds', find_program('integration/test_dds.sh'),
    args : [dds_pub.full_path(), wim_listen.full_path()],
    depends : [dds_pub, wim_listen], env : dds_env,
    suite : 'integration', timeout : 90, is_parallel : false)
  mosquitto_prog = find_program('mosquitto', '/usr/sbin/mosquitto', required : false)
  if mosquitto_prog.found()
    test('mqtt', find_program('integration/test_mqtt.sh'),
      args : [mqtt_pub.full_path(), mosquitto_prog.full_path()],
      depends : [mqtt_pub],
      suite : 'integration', timeout : 120, is_parallel : false)
  endif
endif

# integration: the binaries as a user runs them
test('wim-sim', find_program('integration/test_wim_sim.sh'),
  args : [wim_sim.full_path(), meson.project_source_root()],
  depends : [wim_sim], suite : 'integration', timeout : 180)
test('calibrate', find_program('integration/test_calibrate.sh'),
  args : [wim_sim.full_path(), wim_calibrate.full_path(), wim_process.full_path(),
    meson.project_source_root()],
  depends : [wim_sim, wim_calibrate, wim_process], suite : 'integration', timeout : 300)
# also in 'regression', so that the sanitizer build runs the response's path end to end
test('calibrate-response', find_program('integration/test_response.sh'),
  args : [wim_sim.full_path(), wim_calibrate.full_path(), joint_model_fit.full_path(),
    wim_process.full_path(), meson.project_source_root()],
  depends : [wim_sim, wim_calibrate, joint_model_fit, wim_process],
  suite : ['integration', 'regression'], timeout : 600)
# golden outputs of the correction stage and wim-process's handling of bad input
test('golden', find_program('golden/check.sh'),
  args : [wim_sim.full_path(), wim_process.full_path(), meson.project_source_root()],
  depends : [wim_sim, wim_process], suite : 'regression', timeout : 240)
