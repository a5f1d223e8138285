# The heap gates. The symbol check uses the toolchain's nm (CMAKE_NM), so it also runs for arm64.
add_library(heap_gate_bad STATIC bad_heap.cpp)
set_target_properties(heap_gate_bad PROPERTIES EXCLUDE_FROM_ALL OFF)

add_test(NAME heap_gate_core
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:core> -DEXPECT=clean
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
add_test(NAME heap_gate_self_test
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DLIB=$<TARGET_FILE:heap_gate_bad> -DEXPECT=dirty
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
add_test(NAME core_no_os_headers
  COMMAND ${CMAKE_COMMAND} -DDIR=${PROJECT_SOURCE_DIR}/core -P ${CMAKE_CURRENT_SOURCE_DIR}/check_core_sources.cmake)
