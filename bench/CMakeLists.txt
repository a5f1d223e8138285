# Google Benchmark programs (host only). Results tables live in docs/.
add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE core benchmark::benchmark gapless_warnings)
