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
]
foreach t : unit_tests
  exe = executable('test_' + t, 'unit/test_' + t + '.c',
    dependencies : [wim_dep, cmocka_dep])
  test(t, exe, suite : 'unit', timeout : 120)
endforeach

# Tests of daemon/ (threads, SQLite, real files), built with the daemon. Each helper appends
# its tests to daemon_unit_tests (sorted); test_<name>_exe is kept for integration tests.
if get_option('daemon').allowed()
  daemon_unit_tests = [
    'archive',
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

# Benchmarks: built, never run by meson test (they time, they do not check).
bench_joint = executable('bench_joint', 'bench/bench_joint.c', dependencies : [wim_dep])

clang_format = find_program('clang-format', required : false)
if clang_format.found()
  test('clang-format', find_program('check-format'),
    args : [meson.project_source_root()], suite : 'style')
endif
