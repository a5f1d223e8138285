# Proves the allocation harness catches what it must: std::vector growth and a dynamic Eigen
# matrix (which calls malloc directly), and stays at zero for fixed-size work.
gapless_add_test(test_alloc_counter SOURCES test_alloc_counter.cpp LIBS Eigen3::Eigen ALLOC)
