# libFuzzer targets (preset `fuzz`: clang-14, ASan + UBSan). .ci/run runs each for a bounded time,
# seeded with the real recordings. Add a target with gapless_add_fuzzer(name source.cpp).
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "GAPLESS_FUZZ needs clang (cmake --preset fuzz)")
endif()
function(gapless_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE host_sim_lib)
endfunction()

file(GLOB fuzz_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${fuzz_sources})
  get_filename_component(n ${src} NAME_WE)
  gapless_add_fuzzer(${n} ${src})
endforeach()
# The TOML target also feeds the daemon config parser (gaplessd_lib).
if(TARGET fuzz_model_toml)
  target_link_libraries(fuzz_model_toml PRIVATE gaplessd_lib)
endif()
