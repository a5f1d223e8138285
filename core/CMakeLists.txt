# core: the algorithms. Eigen only; no OS headers, no clock, no I/O, no heap, no exceptions, no RTTI.
# Every .cpp under src/ belongs to it (subfolders included), so rooms can grow without editing this.
file(GLOB_RECURSE GAPLESS_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(core STATIC ${GAPLESS_CORE_SOURCES})
target_include_directories(core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(core PUBLIC Eigen3::Eigen PRIVATE gapless_warnings)
target_compile_options(core PRIVATE -fno-exceptions -fno-rtti)
set_target_properties(core PROPERTIES OUTPUT_NAME core)
