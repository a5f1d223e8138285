# core::dsp filters and interpolation against SciPy golden vectors (golden/, written by
# scripts/gen_golden_dsp.py), plus allocation-free checks of the streaming and segment paths.
gapless_add_test(test_dsp_filters
  SOURCES golden.cpp test_butterworth.cpp test_sos_filter.cpp test_zero_phase.cpp
          test_interpolate.cpp
  LIBS core ALLOC)
target_compile_definitions(test_dsp_filters PRIVATE
  GAPLESS_DSP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")

# host_sim::post filter/fill on Recordings (segments, gaps, states).
gapless_add_test(test_dsp_post SOURCES test_post.cpp LIBS host_sim_lib)

# The same on real recordings, and the two CLI commands end to end.
# (GAPLESS_BIN comes from gapless_add_test.)
gapless_add_test(test_dsp_post_real SOURCES test_post_real.cpp LIBS host_sim_lib REAL_DATA)
