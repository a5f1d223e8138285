gapless_add_test(test_core_basics
  SOURCES test_fixed_vector.cpp test_types.cpp test_histogram.cpp test_source_id_labeler.cpp
  LIBS core ALLOC)
# The SPSC ring across two real threads (also the arm64 check that threads start under qemu).
gapless_add_test(test_spsc_ring SOURCES test_spsc_ring.cpp LIBS core ALLOC)
