# wim: open weigh-in-motion on a sensorised modular expansion joint.
# Top-level build: the pure core (lib/), the daemon (daemon/), the tools (tools/) and the tests.
project('wim', 'c',
  version : '0.1.0',
  license : 'MIT',
  meson_version : '>= 1.0',
  default_options : ['c_std=gnu17', 'warning_level=2', 'buildtype=debugoptimized', 'b_ndebug=if-release'])

cc = meson.get_compiler('c')
add_project_arguments(cc.get_supported_arguments([
  '-Wshadow', '-Wstrict-prototypes', '-Wmissing-prototypes', '-Wformat=2',
  '-Wno-unused-parameter', '-fno-strict-aliasing', '-D_GNU_SOURCE']), language : 'c')

m_dep = cc.find_library('m')
zlib_dep = dependency('zlib')
deflate_dep = dependency('libdeflate')
zstd_dep = dependency('libzstd')
jansson_dep = dependency('jansson')
yaml_dep = dependency('yaml-0.1')
fftw_dep = dependency('fftw3')
lapacke_dep = dependency('lapacke')
lapack_dep = dependency('lapack')
thread_dep = dependency('threads')

conf = configuration_data()
conf.set_quoted('WIM_VERSION', meson.project_version())
conf.set_quoted('WIM_DATADIR', get_option('prefix') / get_option('datadir') / 'wim')
conf.set_quoted('WIM_SOURCE_ROOT', meson.project_source_root())
configure_file(output : 'wim_build_config.h', configuration : conf)
build_inc = include_directories('.')

subdir('lib')
have_dds = false # set by idl/ when Cyclone DDS and idlc are found
if get_option('daemon').allowed()
  subdir('idl')
  subdir('daemon')
  subdir('systemd')
endif
subdir('tools')
subdir('tests')

summary({
  'daemon' : get_option('daemon').allowed(),
  'fuzz targets (libFuzzer)' : get_option('fuzz'),
}, section : 'Features')
