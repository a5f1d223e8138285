gapless_add_test(test_host_engine_real SOURCES test_sim_real.cpp LIBS host_sim_lib REAL_DATA
  TIMEOUT 600)
