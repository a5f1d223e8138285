gapless_add_test(test_loop_virtual_time SOURCES test_loop.cpp LIBS firmware_app hal_sim ALLOC)
