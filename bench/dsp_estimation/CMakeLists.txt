# Per-sample cost of the estimation toolkit (Kalman3, fixed-lag RTS, predictors, rigid fit) and
# whole-segment RTS throughput. Results: docs/KALMAN.md.
add_executable(bench_dsp_estimation bench_dsp_estimation.cpp)
target_link_libraries(bench_dsp_estimation PRIVATE core benchmark::benchmark gapless_warnings)
