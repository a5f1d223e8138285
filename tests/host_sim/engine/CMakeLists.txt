gapless_add_test(test_host_engine SOURCES test_sim.cpp LIBS host_sim_lib
  NO_EMULATOR "on arm64 model learning finds 2 clusters instead of 1 on the synthetic arm and the sim scores differ (engine not yet robust to rounding; issue 5)")
