# daemon/: wimd's threads and plug-ins (sources, the correction stage's driver, the archive,
# the publishers). Each helper appends its own files to wimd_sources, one group per line block.
fs = import('fs')
mosquitto_dep = dependency('libmosquitto', required : get_option('daemon'))
systemd_dep = dependency('libsystemd', required : get_option('daemon'))

wimd_sources = []
wimd_deps = [wim_dep, thread_dep]

# core: main loop, processing thread, queues, sources, logging (a library of its own, so that
# unit tests can drive the sources)
wimd_core_sources = files(
  'log.c',
  'process.c',
  'queue.c',
  'source.c',
  'source_file.c',
  'source_sim.c',
  'source_tcp.c',
  'source_udp.c',
)
wimd_sources += files(
  'main.c',
  'outputs.c',
)
wimd_deps += [systemd_dep]

# publishers: DDS and MQTT
if have_dds and mosquitto_dep.found()
  wimd_sources += files(
    'sink_dds.c',
  )
  wimd_deps += [wim_idl_dep, mosquitto_dep]
endif
wimd_inc = include_directories('.')

if systemd_dep.found()
  wimd_core = static_library('wimd-core', wimd_core_sources,
    include_directories : wimd_inc,
    dependencies : [wim_dep, thread_dep, systemd_dep])
  wimd_core_dep = declare_dependency(link_with : wimd_core, include_directories : wimd_inc,
    dependencies : [wim_dep, thread_dep, systemd_dep])
endif

# wimd itself: the core above with the archive, the publishers and the correction stage
# (TEMPORARY guard until those branches are merged: d-archive, d-pubsub, the lead's pipeline)
if systemd_dep.found() and fs.exists('archive.c') and fs.exists('sink_dds.c') and fs.exists('sink_mqtt.c') and fs.exists(meson.project_source_root() / 'lib' / 'pipeline.c')
  wimd = executable('wimd', wimd_sources,
    link_with : wimd_core,
    include_directories : wimd_inc,
    dependencies : wimd_deps,
    install : true,
    install_dir : get_option('sbindir'))
endif
