# The synthetic scene behind the engine benchmark and the latency probe, and
# `gapless probe-latency` against a loopback gaplessd (fields sane, counts > 0; no timing asserted).
gapless_add_test(test_synthetic_scene SOURCES test_synthetic_scene.cpp LIBS host_sim_lib)
gapless_add_test(test_probe_latency SOURCES test_probe_latency.cpp LIBS host_sim_lib TIMEOUT 120
  NO_EMULATOR "the reader thread of ReaderFrameSource never starts under qemu-user 7.2 (hang before any syscall; under investigation)")
add_dependencies(test_probe_latency gaplessd gapless)
