# Proves the allocation harness catches what it must: std::vector growth and a dynamic Eigen
# matrix (which calls malloc directly), and stays at zero for fixed-size work.
gapless_add_test(test_alloc_counter SOURCES test_alloc_counter.cpp LIBS Eigen3::Eigen ALLOC)

# The real-data switch itself: with the folder present the test runs; pointed at a missing
# folder, the same binary says why it skips (and exits 77), or fails when data is required.
gapless_add_test(test_real_data_present SOURCES test_real_data_present.cpp REAL_DATA)
add_test(NAME test_real_data_skip_message COMMAND test_real_data_present)
set_tests_properties(test_real_data_skip_message PROPERTIES
  ENVIRONMENT "GAPLESS_DATA=/nonexistent/gapless-data;GAPLESS_REQUIRE_DATA=0"
  PASS_REGULAR_EXPRESSION "real recordings not found at '/nonexistent/gapless-data'.*SKIPPED")
add_test(NAME test_real_data_required COMMAND test_real_data_present)
set_tests_properties(test_real_data_required PROPERTIES
  ENVIRONMENT "GAPLESS_DATA=/nonexistent/gapless-data;GAPLESS_REQUIRE_DATA=1" WILL_FAIL TRUE)
