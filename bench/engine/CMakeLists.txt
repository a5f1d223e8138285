# Engine cost (issue 5): gapless_bench_engine times Engine::step per frame (mean, p50, p99, max)
# over synthetic scenes; gapless_engine_callgrind steps the same scenes for callgrind's
# instruction counts. scripts/measure-engine-cost runs both and writes docs/ENGINE_COST.md.
add_executable(gapless_bench_engine bench_engine.cpp)
target_link_libraries(gapless_bench_engine PRIVATE host_sim_lib benchmark::benchmark gapless_warnings)

add_executable(gapless_engine_callgrind engine_callgrind.cpp)
target_link_libraries(gapless_engine_callgrind PRIVATE host_sim_lib gapless_warnings)
