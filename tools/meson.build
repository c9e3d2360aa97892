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
