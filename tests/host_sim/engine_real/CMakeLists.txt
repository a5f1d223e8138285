gapless_add_test(test_host_engine_real SOURCES test_sim_real.cpp LIBS host_sim_lib REAL_DATA
  TIMEOUT 600
  NO_EMULATOR "the engine's decisions on arm64 differ from the host's (see test_host_engine); issue 5")
