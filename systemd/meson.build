# systemd/: the service unit, installed by `meson install`: into systemd's own unit directory
# for a /usr prefix (a distribution package), else under the prefix (/usr/local/lib/systemd/
# system is on systemd's search path too).
unitdir = get_option('prefix') / 'lib' / 'systemd' / 'system'
systemd_pc = dependency('systemd', required : false)
if systemd_pc.found() and get_option('prefix') == '/usr'
  unitdir = systemd_pc.get_variable(pkgconfig : 'systemdsystemunitdir', default_value : unitdir)
endif
unit_conf = configuration_data()
unit_conf.set('sbindir', get_option('prefix') / get_option('sbindir'))
unit_conf.set('docdir', get_option('prefix') / get_option('datadir') / 'doc' / 'wim')
wimd_service = configure_file(input : 'wimd.service.in', output : 'wimd.service',
  configuration : unit_conf, install : true, install_dir : unitdir)
