# The test suite. Catch2 2.13 (Debian) through CTest; every binary also runs for arm64 under qemu
# (the toolchain's CMAKE_CROSSCOMPILING_EMULATOR).
find_package(Catch2 2.13 REQUIRED)

# Shared mains, compiled once.
add_library(test_main OBJECT support/catch_main.cpp support/run_cli.cpp support/data_dir.cpp)
target_include_directories(test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(test_main PUBLIC Catch2::Catch2)
target_compile_definitions(test_main PRIVATE GAPLESS_DATA_DIR="${GAPLESS_DATA_DIR}")
add_library(test_data_main OBJECT support/data_main.cpp support/data_dir.cpp support/run_cli.cpp)
target_include_directories(test_data_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(test_data_main PUBLIC Catch2::Catch2 PRIVATE gapless_warnings)
target_compile_definitions(test_data_main PRIVATE GAPLESS_DATA_DIR="${GAPLESS_DATA_DIR}")
# GCC 12 reports a false -Wmaybe-uninitialized inside Catch2's runner (std::function in <regex>)
# when built with sanitizers at -O1; the runner is third-party code compiled in this one file.
set_source_files_properties(support/data_main.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

# Allocation-counting harness: replaces operator new/delete and wraps malloc/calloc/realloc.
add_library(alloc_counter OBJECT support/alloc_counter.cpp)
target_include_directories(alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(alloc_counter PRIVATE gapless_warnings)
target_link_options(alloc_counter INTERFACE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)

# Programs that tests run (CLI tests): under cross builds prefixed by the emulator, so a test can
# run "$GAPLESS_BIN args" through popen() on any build. Set for every gapless_add_test test; a test
# that sets its own ENVIRONMENT must include ${GAPLESS_TEST_ENV}.
if(CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " GAPLESS_RUN_PREFIX)
  string(APPEND GAPLESS_RUN_PREFIX " ")
else()
  set(GAPLESS_RUN_PREFIX "")
endif()
set(GAPLESS_TEST_ENV
  "GAPLESS_BIN=${GAPLESS_RUN_PREFIX}$<TARGET_FILE:gapless>"
  "GAPLESSD_BIN=${GAPLESS_RUN_PREFIX}$<TARGET_FILE:gaplessd>"
  "GAPLESS_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# gapless_add_test(NAME SOURCES a.cpp b.cpp LIBS core ... [REAL_DATA] [ALLOC] [LABELS l...])
#   REAL_DATA: needs ../shared/data (or GAPLESS_DATA); skipped with a message when absent,
#              a failure when GAPLESS_REQUIRE_DATA=1 (CI).
#   ALLOC:     links the allocation-counting harness.
#   NO_EMULATOR "why": built for every target, but under a cross build's emulator (qemu-user) the
#              test is reported as skipped with that reason instead of run.
function(gapless_add_test name)
  cmake_parse_arguments(T "REAL_DATA;ALLOC" "TIMEOUT;NO_EMULATOR" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} Catch2::Catch2 gapless_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  if(T_REAL_DATA)
    target_link_libraries(${name} PRIVATE test_data_main)
  else()
    target_link_libraries(${name} PRIVATE test_main)
  endif()
  if(T_ALLOC)
    target_link_libraries(${name} PRIVATE alloc_counter)
  endif()
  if(T_NO_EMULATOR AND CMAKE_CROSSCOMPILING_EMULATOR)
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -E echo "SKIPPED under ${CMAKE_CROSSCOMPILING_EMULATOR}: ${T_NO_EMULATOR}")
    set_tests_properties(${name} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED under")
    return()
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "${GAPLESS_TEST_ENV}")
  if(T_TIMEOUT)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  endif()
  if(T_LABELS)
    set_tests_properties(${name} PROPERTIES LABELS "${T_LABELS}")
  endif()
endfunction()

# Each room's folder, and every subfolder of a room that has a CMakeLists.txt, is added:
# new test folders need no edit here.
foreach(room heap_gate support core hal firmware host_sim)
  add_subdirectory(${room})
  file(GLOB subs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*/CMakeLists.txt)
  foreach(sub ${subs})
    get_filename_component(dir ${sub} DIRECTORY)
    add_subdirectory(${dir})
  endforeach()
endforeach()
