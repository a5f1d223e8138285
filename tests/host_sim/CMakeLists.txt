gapless_add_test(test_host_basics SOURCES test_recording.cpp test_cli.cpp LIBS host_sim_lib)
set_tests_properties(test_host_basics PROPERTIES
  ENVIRONMENT "GAPLESS_BIN=$<TARGET_FILE:gapless>;GAPLESS_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
