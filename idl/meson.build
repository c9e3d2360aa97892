# idl/: the DDS types (wim.idl) compiled by Cyclone DDS's idlc into wim.c/wim.h, and the
# record <-> sample conversion, as one static library that wimd, wim-listen and the tests link.
ddsc_dep = dependency('CycloneDDS', method : 'pkg-config', required : get_option('daemon'))
idlc = find_program('idlc', required : get_option('daemon'))
have_dds = ddsc_dep.found() and idlc.found()
if have_dds
  wim_idl_gen = custom_target('wim-idl',
    input : 'wim.idl',
    output : ['wim.c', 'wim.h'],
    command : [idlc, '-o', '@OUTDIR@', '@INPUT@'])
  wim_idl_lib = static_library('wim_idl', wim_idl_gen, 'wim_dds.c',
    include_directories : include_directories('.'),
    dependencies : [wim_dep, ddsc_dep])
  wim_idl_dep = declare_dependency(link_with : wim_idl_lib,
    sources : wim_idl_gen[1],
    include_directories : include_directories('.'),
    dependencies : [wim_dep, ddsc_dep])
endif
