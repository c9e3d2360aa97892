# tools/: command-line programs built on lib/ (and, for some, on the daemon's pipeline).

# wim-listen: DDS subscriber printing wimd's samples as JSON lines (needs Cyclone DDS)
if have_dds
  wim_listen = executable('wim-listen', 'wim-listen.c',
    dependencies : [wim_dep, wim_idl_dep, jansson_dep],
    install : true)
endif
