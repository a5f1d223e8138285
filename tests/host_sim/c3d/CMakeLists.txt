# C3D reader/writer tests. test_c3d: hand-built files, synthetic round trips and the committed
# fuzz regressions (no real data needed). test_c3d_real: the real recordings in ../shared/data.
gapless_add_test(test_c3d SOURCES test_c3d_format.cpp test_c3d_regressions.cpp LIBS host_sim_lib)
target_compile_definitions(test_c3d PRIVATE
  C3D_REGRESSION_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
gapless_add_test(test_c3d_real SOURCES test_c3d_real.cpp LIBS host_sim_lib REAL_DATA)
