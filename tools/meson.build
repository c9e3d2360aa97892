# tools/: command-line programs built on lib/ (and, for some, on the daemon's pipeline).
wim_sim = executable('wim-sim',
  'wim-sim/main.c', 'wim-sim/cmd_run.c', 'wim-sim/cmd_modes.c', 'wim-sim/cmd_convert.c',
  'wim-sim/cmd_amplification.c', 'wim-sim/cmd_spectral.c',
  dependencies : [wim_dep], install : true)
wim_process = executable('wim-process', 'wim-process.c',
  dependencies : [wim_dep], install : true)
wim_accuracy = executable('wim-accuracy', 'wim-accuracy.c',
  dependencies : [wim_dep], install : true)
wim_calibrate = executable('wim-calibrate', 'wim-calibrate.c',
  dependencies : [wim_dep], install : true)

# wim-listen: DDS subscriber printing wimd's samples as JSON lines (needs Cyclone DDS)
if have_dds
  wim_listen = executable('wim-listen', 'wim-listen.c',
    dependencies : [wim_dep, wim_idl_dep, jansson_dep],
    install : true)
endif

if get_option('daemon').allowed()
  # the operators' query tool reads the daemon's archive (snippet decoding is in daemon/archive.c)
  wim_query_exe = executable('wim-query', 'wim-query.c',
    dependencies : [wimd_dep],
    install : true)
endif
