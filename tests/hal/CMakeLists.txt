gapless_add_test(test_hal_sim SOURCES test_sim_hal.cpp LIBS hal_sim)
gapless_add_test(test_hal_linux SOURCES test_linux_hal.cpp LIBS hal_linux)
