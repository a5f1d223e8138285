# Text formats (TRC, Vicon CSV, Qualisys TSV, wide/headerless CSV), format dispatch and the
# `gapless info` / `gapless convert` commands.
#   test_text_io:      hand-written inputs, synthetic round trips, committed fuzz regressions.
#   test_text_io_real: every real recording in ../shared/data, twins, real round trips.
#   test_text_io_cli:  the real `gapless` binary on real files (GAPLESS_BIN from CTest).
gapless_add_test(test_text_io SOURCES test_text_formats.cpp LIBS host_sim_lib)
target_compile_definitions(test_text_io PRIVATE
  TEXT_IO_REGRESSION_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
gapless_add_test(test_text_io_real SOURCES test_text_real.cpp LIBS host_sim_lib REAL_DATA)
gapless_add_test(test_text_io_cli SOURCES test_text_cli.cpp LIBS host_sim_lib REAL_DATA)
add_dependencies(test_text_io_cli gapless)
