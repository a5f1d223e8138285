# Google Benchmark programs (host only). Results tables live in docs/. Every subfolder with a
# CMakeLists.txt is added, so new benchmark folders need no edit here.
add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE core benchmark::benchmark gapless_warnings)

file(GLOB subs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/CMakeLists.txt)
foreach(sub ${subs})
  get_filename_component(dir ${sub} DIRECTORY)
  add_subdirectory(${dir})
endforeach()
