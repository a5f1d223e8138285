# firmware_app: the fixed-rate loop and the wiring of core to a HAL. It sees only hal_api; the
# executable picks the HAL at link time (gaplessd: hal_linux; the host simulator: hal_sim).
add_library(firmware_app STATIC loop.cpp)
target_include_directories(firmware_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(firmware_app PUBLIC hal_api core PRIVATE gapless_warnings)

add_executable(gaplessd main.cpp)
target_link_libraries(gaplessd PRIVATE firmware_app hal_linux gapless_warnings)
install(TARGETS gaplessd RUNTIME DESTINATION bin)
