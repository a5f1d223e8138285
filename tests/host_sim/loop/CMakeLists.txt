# The simulated box (firmware::Loop over hal_sim with firmware::EngineProcessor, as `gapless sim`
# and `gapless demo` run it) against the engine driven directly: bit-identical output frames.
gapless_add_test(test_host_loop_identity SOURCES test_loop_identity.cpp LIBS host_sim_lib)
gapless_add_test(test_host_loop_identity_real SOURCES test_loop_identity_real.cpp LIBS host_sim_lib
  REAL_DATA)
