# gaplessd: config validation (every field's error names the field), the real binary's
# --check-config on the example config, and the daemon on loopback (UDP in/out, names and stats
# messages, sd_notify, SIGTERM).
gapless_add_test(test_daemon_config SOURCES test_config.cpp LIBS gaplessd_lib)
gapless_add_test(test_gaplessd SOURCES test_gaplessd.cpp LIBS gaplessd_lib TIMEOUT 120)
add_dependencies(test_gaplessd gaplessd)
gapless_add_test(test_e2e_loopback SOURCES test_e2e_loopback.cpp LIBS host_sim_lib REAL_DATA
  TIMEOUT 180)
add_dependencies(test_e2e_loopback gaplessd gapless)
# Own copies of the TOML readers with assert() live in every build type (the test's header says
# why); the libraries' copies of these objects are then not linked.
gapless_add_test(test_toml_bad_input SOURCES test_toml_bad_input.cpp
  ${PROJECT_SOURCE_DIR}/firmware/config.cpp ${PROJECT_SOURCE_DIR}/firmware/model_file.cpp
  LIBS firmware_app hal_linux)
target_compile_options(test_toml_bad_input PRIVATE -UNDEBUG)
target_include_directories(test_toml_bad_input PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)
target_include_directories(test_toml_bad_input SYSTEM PRIVATE
  ${PROJECT_BINARY_DIR}/firmware/tomlpp_include)
gapless_add_test(test_stats_line SOURCES test_stats_line.cpp LIBS gaplessd_lib)
