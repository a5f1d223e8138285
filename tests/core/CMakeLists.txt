gapless_add_test(test_core_basics
  SOURCES test_fixed_vector.cpp test_types.cpp test_histogram.cpp test_source_id_labeler.cpp
  LIBS core ALLOC)
# The SPSC ring across two real threads hangs under qemu-user on this 2-core machine (also seen
# with the Linux reader-thread tests); it runs natively and under ASan.
gapless_add_test(test_spsc_ring SOURCES test_spsc_ring.cpp LIBS core ALLOC
  NO_EMULATOR "two busy threads hang under qemu-user 7.2 here (cause under investigation)")
