# hal_api: the interfaces the firmware sees. hal_linux and hal_sim implement them; each executable
# links exactly one implementation.
add_library(hal_api INTERFACE)
target_include_directories(hal_api INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hal_api INTERFACE core)

file(GLOB_RECURSE GAPLESS_HAL_LINUX_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/linux/*.cpp)
add_library(hal_linux STATIC ${GAPLESS_HAL_LINUX_SOURCES})
target_include_directories(hal_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/linux/include)
target_link_libraries(hal_linux PUBLIC hal_api PkgConfig::GPIOD PkgConfig::SYSTEMD PRIVATE gapless_warnings)
find_package(Threads REQUIRED)
target_link_libraries(hal_linux PUBLIC Threads::Threads)

file(GLOB_RECURSE GAPLESS_HAL_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_library(hal_sim STATIC ${GAPLESS_HAL_SIM_SOURCES})
target_include_directories(hal_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sim/include)
target_link_libraries(hal_sim PUBLIC hal_api PRIVATE gapless_warnings)
