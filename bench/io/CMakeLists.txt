# File-format I/O benchmark (plain timing program: peak memory needs one process per operation,
# which Google Benchmark does not give). Results table: docs/IO_PERFORMANCE.md.
add_executable(bench_io bench_io.cpp)
target_link_libraries(bench_io PRIVATE host_sim_lib gapless_warnings)
