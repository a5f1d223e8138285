gapless_add_test(test_host_basics SOURCES test_recording.cpp test_cli.cpp LIBS host_sim_lib)
