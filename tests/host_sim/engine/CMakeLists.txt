gapless_add_test(test_host_engine SOURCES test_sim.cpp LIBS host_sim_lib)
