gapless_add_test(test_core_engine SOURCES test_engine.cpp LIBS core)
gapless_add_test(test_core_engine_alloc SOURCES test_engine_alloc.cpp LIBS core ALLOC)
