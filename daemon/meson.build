# daemon/: wimd, the long-running daemon: its threads and plug-ins (sources, the processing
# thread, the archive, the publishers). Everything but main.c is one static library that the
# tests and tools link (wimd_dep). Each helper appends its sources to wimd_sources (one per
# line, sorted) and its dependencies to wimd_deps.
sqlite_dep = dependency('sqlite3')
mosquitto_dep = dependency('libmosquitto', required : get_option('daemon'))
systemd_dep = dependency('libsystemd', required : get_option('daemon'))

wimd_deps = [wim_dep, thread_dep, zlib_dep, zstd_dep, jansson_dep]
wimd_deps += [sqlite_dep]
wimd_deps += [systemd_dep]

wimd_sources = files(
  'archive.c',
  'log.c',
  'process.c',
  'queue.c',
  'source.c',
  'source_file.c',
  'source_sim.c',
  'source_tcp.c',
  'source_udp.c',
)

# publishers: DDS and MQTT
if have_dds and mosquitto_dep.found()
  wimd_sources += files(
    'sink_dds.c',
    'sink_mqtt.c',
  )
  wimd_deps += [wim_idl_dep, mosquitto_dep]
endif
wimd_inc = include_directories('.')

wimd_lib = static_library('wimd', wimd_sources,
  include_directories : wimd_inc,
  dependencies : wimd_deps)
wimd_dep = declare_dependency(link_with : wimd_lib,
  include_directories : wimd_inc,
  dependencies : wimd_deps)

# wimd itself: main loop and the outputs' wiring on top of the library
if have_dds and mosquitto_dep.found() and systemd_dep.found()
  wimd = executable('wimd', 'main.c', 'outputs.c',
    dependencies : wimd_dep,
    install : true,
    install_dir : get_option('sbindir'))
endif
