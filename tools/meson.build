# tools/: command-line programs built on lib/ (and, for some, on the daemon's pipeline).

if get_option('daemon').allowed()
  # the operators' query tool reads the daemon's archive (snippet decoding is in daemon/archive.c)
  wim_query_exe = executable('wim-query', 'wim-query.c',
    dependencies : [wimd_dep],
    install : true)
endif
