# daemon/: wimd, the long-running daemon. Each helper appends its sources to wimd_sources (one
# per line, sorted) and its dependencies to wimd_deps; the tests link wimd_dep.
sqlite_dep = dependency('sqlite3')

wimd_deps = [wim_dep, thread_dep, zlib_dep, jansson_dep]
wimd_deps += [sqlite_dep]

wimd_sources = files(
  'archive.c',
  'log.c',
)

wimd_lib = static_library('wimd', wimd_sources,
  dependencies : wimd_deps)
wimd_dep = declare_dependency(link_with : wimd_lib,
  include_directories : include_directories('.'),
  dependencies : wimd_deps)
