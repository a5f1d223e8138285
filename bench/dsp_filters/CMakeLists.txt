# core::dsp filter and interpolation benchmarks (Google Benchmark), and the end-of-data /
# gap-fill study on real recordings whose tables are in docs/FILTERS.md.
add_executable(bench_dsp_filters bench_dsp_filters.cpp)
target_link_libraries(bench_dsp_filters PRIVATE core benchmark::benchmark gapless_warnings)

add_executable(dsp_filters_study dsp_filters_study.cpp)
target_link_libraries(dsp_filters_study PRIVATE host_sim_lib gapless_warnings)
target_compile_definitions(dsp_filters_study PRIVATE GAPLESS_DATA_DIR="${GAPLESS_DATA_DIR}")
