# host_sim: the `gapless` desktop tool (file formats, simulator, evaluation, post-processing).
# May allocate freely and use exceptions internally; reports errors as one line + exit code.
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

file(GLOB_RECURSE GAPLESS_HOST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(host_sim_lib STATIC ${GAPLESS_HOST_SOURCES})
target_include_directories(host_sim_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(host_sim_lib PUBLIC core hal_sim firmware_app firmware_model_file CLI11::CLI11
  Threads::Threads
  PRIVATE gapless_warnings)

add_executable(gapless main.cpp)
target_link_libraries(gapless PRIVATE host_sim_lib gapless_warnings)
install(TARGETS gapless RUNTIME DESTINATION bin)
