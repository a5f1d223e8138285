# gaplessd: config validation (every field's error names the field), the real binary's
# --check-config on the example config, and the daemon on loopback (UDP in/out, names and stats
# messages, sd_notify, SIGTERM).
gapless_add_test(test_daemon_config SOURCES test_config.cpp LIBS gaplessd_lib)
gapless_add_test(test_gaplessd SOURCES test_gaplessd.cpp LIBS gaplessd_lib TIMEOUT 120)
add_dependencies(test_gaplessd gaplessd)
gapless_add_test(test_e2e_loopback SOURCES test_e2e_loopback.cpp LIBS host_sim_lib REAL_DATA
  TIMEOUT 180)
add_dependencies(test_e2e_loopback gaplessd gapless)
