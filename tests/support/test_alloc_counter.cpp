#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <memory>
#include <vector>

#include "alloc_counter.hpp"

TEST_CASE("alloc counter catches std::vector growth") {
  std::vector<int> v;
  alloc_counter::arm();
  for (int i = 0; i < 100; ++i) {
    v.push_back(i);
  }
  const auto n = alloc_counter::disarm();
  CHECK(n > 0);
  CHECK(v.size() == 100);
}

TEST_CASE("alloc counter catches a dynamic Eigen matrix (malloc, not operator new)") {
  alloc_counter::arm();
  Eigen::MatrixXf m = Eigen::MatrixXf::Random(17, 9);
  const float s = m.sum();
  const auto n = alloc_counter::disarm();
  CHECK(n >= 1);
  CHECK(s == s);
}

// Stores a pointer where the optimiser must assume it is read, so an unused malloc/free pair is
// not elided.
static void* volatile g_escape = nullptr;

TEST_CASE("alloc counter catches malloc, calloc, realloc and make_unique") {
  alloc_counter::arm();
  void* a = std::malloc(32);
  const auto after_malloc = alloc_counter::count();
  void* b = std::calloc(4, 8);
  g_escape = b;
  const auto after_calloc = alloc_counter::count();
  a = std::realloc(a, 64);
  const auto after_realloc = alloc_counter::count();
  auto u = std::make_unique<int[]>(10);
  const auto n = alloc_counter::disarm();
  CHECK(after_malloc == 1);
  CHECK(after_calloc == 2);
  CHECK(after_realloc == 3);
  std::free(a);
  std::free(b);
  CHECK(n == 4);
  CHECK(u != nullptr);
}

TEST_CASE("alloc counter stays at zero for fixed-size work") {
  Eigen::Matrix3f a = Eigen::Matrix3f::Identity();
  alloc_counter::arm();
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Matrix3f b = a * 1.001F;
    a = b;
  }
  Eigen::JacobiSVD<Eigen::Matrix3f> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3f sv = svd.singularValues();
  const auto n = alloc_counter::disarm();
  CHECK(n == 0);
  CHECK(sv(0) > 0.0F);
}

TEST_CASE("disarmed allocations are not counted") {
  alloc_counter::arm();
  (void)alloc_counter::disarm();
  std::vector<int> v(1000, 1);
  CHECK(alloc_counter::count() == 0);
  CHECK(v.back() == 1);
}
