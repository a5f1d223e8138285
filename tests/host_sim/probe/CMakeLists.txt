# The synthetic scene behind the engine benchmark and the latency probe, and
# `gapless probe-latency` against a loopback gaplessd (fields sane, counts > 0; no timing asserted).
gapless_add_test(test_synthetic_scene SOURCES test_synthetic_scene.cpp LIBS host_sim_lib)
gapless_add_test(test_probe_latency SOURCES test_probe_latency.cpp LIBS host_sim_lib TIMEOUT 180)
add_dependencies(test_probe_latency gaplessd gapless)
