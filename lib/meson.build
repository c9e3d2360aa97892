# lib/: the pure core, built as one static library that the daemon, the tools and the
# tests link. Subdirectories append their sources to wim_lib_sources.
wim_inc = include_directories('include')
wim_lib_sources = files(
  'accuracy.c',
  'assembly.c',
  'calibrate.c',
  'capture.c',
  'classify.c',
  'common.c',
  'config.c',
  'deconv.c',
  'event.c',
  'linalg.c',
  'meta.c',
  'pipeline.c',
  'record.c',
  'response.c',
  'stream.c',
  'yamldoc.c',
)
subdir('sim')

wim_lib_deps = [m_dep, zlib_dep, deflate_dep, jansson_dep, yaml_dep, fftw_dep, lapacke_dep, lapack_dep]
wim_lib = static_library('wim', wim_lib_sources,
  include_directories : [wim_inc, build_inc],
  dependencies : wim_lib_deps)
wim_dep = declare_dependency(link_with : wim_lib,
  include_directories : [wim_inc, build_inc],
  dependencies : wim_lib_deps)
