gapless_add_test(test_core_basics
  SOURCES test_fixed_vector.cpp test_spsc_ring.cpp test_types.cpp test_histogram.cpp
          test_source_id_labeler.cpp
  LIBS core ALLOC)
