# Fuzz targets. Every target builds twice: with a replay/mutation driver (fuzz_driver.c) that
# runs in the normal and the sanitizer builds, and, with -Dfuzz=true under clang, as a
# libFuzzer binary that tools/run-tests runs for a few seconds each.
fuzz_targets = {
  'frame' : 'fuzz_frame.c',
  'yaml' : 'fuzz_yaml.c',
  'meta' : 'fuzz_meta.c',
  'config' : 'fuzz_config.c',
  'pipeline' : 'fuzz_pipeline.c',
}
foreach name, src : fuzz_targets
  drv = executable('fuzz_' + name + '_replay', [src, 'fuzz_driver.c'],
    dependencies : [wim_dep])
  test('fuzz-' + name, drv,
    args : ['-runs=20000', meson.current_source_dir() / 'corpus' / name],
    suite : 'fuzz', timeout : 300)
  if get_option('fuzz')
    executable('fuzz_' + name, src,
      dependencies : [wim_dep],
      c_args : ['-fsanitize=fuzzer'],
      link_args : ['-fsanitize=fuzzer'])
  endif
endforeach
