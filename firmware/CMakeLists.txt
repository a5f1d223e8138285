# firmware_app: the fixed-rate loop and the wiring of core to a HAL. It sees only hal_api; the
# executable picks the HAL at link time (gaplessd: hal_linux; the host simulator: hal_sim).
add_library(firmware_app STATIC loop.cpp engine_processor.cpp)
target_include_directories(firmware_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(firmware_app PUBLIC hal_api core PRIVATE gapless_warnings)

# toml++ (Debian libtomlplusplus-dev) is header-only here. Its headers sit in /usr/include, which a
# cross build must not put on its include path (host libc headers), so a build-tree folder holding
# only a link to toml++ is used instead.
find_path(GAPLESS_TOMLPP_DIR toml++/toml.h PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH REQUIRED)
set(GAPLESS_TOMLPP_SHIM ${CMAKE_CURRENT_BINARY_DIR}/tomlpp_include)
file(MAKE_DIRECTORY ${GAPLESS_TOMLPP_SHIM})
if(NOT EXISTS ${GAPLESS_TOMLPP_SHIM}/toml++)
  file(CREATE_LINK ${GAPLESS_TOMLPP_DIR}/toml++ ${GAPLESS_TOMLPP_SHIM}/toml++ SYMBOLIC)
endif()

# firmware_model_file: the marker model TOML reader/writer (docs/MODEL_FORMAT.md), the one
# implementation used by gaplessd and by the host tool (host_sim_lib links it).
add_library(firmware_model_file STATIC model_file.cpp)
target_include_directories(firmware_model_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(firmware_model_file SYSTEM PRIVATE ${GAPLESS_TOMLPP_SHIM})
target_link_libraries(firmware_model_file PUBLIC core PRIVATE gapless_warnings)

# gaplessd_lib: the daemon's pieces that tests also use (config, stats report); Linux HAL.
add_library(gaplessd_lib STATIC config.cpp stats_report.cpp)
target_include_directories(gaplessd_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(gaplessd_lib SYSTEM PRIVATE ${GAPLESS_TOMLPP_SHIM})
target_link_libraries(gaplessd_lib PUBLIC firmware_app firmware_model_file hal_linux
  PRIVATE gapless_warnings)

add_executable(gaplessd main.cpp)
target_link_libraries(gaplessd PRIVATE gaplessd_lib firmware_app hal_linux gapless_warnings)
install(TARGETS gaplessd RUNTIME DESTINATION bin)
install(FILES systemd/gaplessd.service DESTINATION lib/systemd/system)
install(FILES gaplessd.example.toml DESTINATION share/doc/gapless)
