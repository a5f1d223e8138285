# gapless_accuracy: the gap study on real recordings (docs/ACCURACY.md) and the Kalman noise
# measurement (docs/KALMAN.md). Host only; the library code is host_sim/src/accuracy/.
add_executable(gapless_accuracy gapless_accuracy.cpp)
target_include_directories(gapless_accuracy PRIVATE ${PROJECT_SOURCE_DIR}/host_sim/src)
target_link_libraries(gapless_accuracy PRIVATE host_sim_lib gapless_warnings)
target_compile_definitions(gapless_accuracy PRIVATE GAPLESS_DATA_DIR="${GAPLESS_DATA_DIR}")
