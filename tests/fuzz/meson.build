# Fuzz targets. Every target builds twice: with a replay/mutation driver (fuzz_driver.c) that
# runs in the normal and the sanitizer builds, and, with -Dfuzz=true under clang, as a
# libFuzzer binary that tools/run-tests runs for a few seconds each.
# name: [source, replayed mutations] (a pipeline run pushes many frames: fewer of them)
fuzz_targets = {
  'frame' : ['fuzz_frame.c', 20000],
  'yaml' : ['fuzz_yaml.c', 20000],
  'meta' : ['fuzz_meta.c', 20000],
  'config' : ['fuzz_config.c', 20000],
  'pipeline' : ['fuzz_pipeline.c', 2000],
  'lines' : ['fuzz_lines.c', 20000],
}
foreach name, t : fuzz_targets
  src = t[0]
  drv = executable('fuzz_' + name + '_replay', [src, 'fuzz_driver.c'],
    dependencies : [wim_dep])
  test('fuzz-' + name, drv,
    args : ['-runs=' + t[1].to_string(), meson.current_source_dir() / 'corpus' / name],
    suite : 'fuzz', timeout : 300)
  if get_option('fuzz')
    executable('fuzz_' + name, src,
      dependencies : [wim_dep],
      c_args : ['-fsanitize=fuzzer'],
      link_args : ['-fsanitize=fuzzer'])
  endif
endforeach
