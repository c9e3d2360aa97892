# daemon/: wimd's threads and plug-ins (sources, the correction stage's driver, the archive,
# the publishers). Each helper appends its own files to wimd_sources, one group per line block.
mosquitto_dep = dependency('libmosquitto', required : get_option('daemon'))

wimd_sources = []
wimd_deps = [wim_dep, thread_dep]

# publishers: DDS and MQTT
if have_dds and mosquitto_dep.found()
  wimd_sources += files(
    'sink_dds.c',
    'sink_mqtt.c',
  )
  wimd_deps += [wim_idl_dep, mosquitto_dep]
endif
wimd_inc = include_directories('.')
