#include <catch2/catch.hpp>

#include "core/fixed_vector.hpp"

using core::FixedVector;
using core::Status;

TEST_CASE("FixedVector push reports kFull at capacity and keeps contents") {
  FixedVector<int, 3> v;
  CHECK(v.empty());
  CHECK(v.push_back(1) == Status::kOk);
  CHECK(v.push_back(2) == Status::kOk);
  CHECK(v.push_back(3) == Status::kOk);
  CHECK(v.full());
  CHECK(v.push_back(4) == Status::kFull);
  REQUIRE(v.size() == 3);
  CHECK(v[0] == 1);
  CHECK(v[2] == 3);
  CHECK(v.back() == 3);
}

TEST_CASE("FixedVector erase keeps order, rejects out of range") {
  FixedVector<int, 8> v;
  for (int i = 0; i < 5; ++i) {
    REQUIRE(v.push_back(i) == Status::kOk);
  }
  CHECK(v.erase(1) == Status::kOk);
  CHECK(v.size() == 4);
  CHECK(v[0] == 0);
  CHECK(v[1] == 2);
  CHECK(v[3] == 4);
  CHECK(v.erase(4) == Status::kInvalidArgument);
  int sum = 0;
  for (int x : v) {
    sum += x;
  }
  CHECK(sum == 0 + 2 + 3 + 4);
}

TEST_CASE("FixedVector pop, resize and clear") {
  FixedVector<int, 4> v;
  CHECK(v.pop_back() == Status::kNoData);
  CHECK(v.resize(5) == Status::kFull);
  CHECK(v.size() == 0);
  CHECK(v.resize(3) == Status::kOk);
  CHECK(v.size() == 3);
  CHECK(v[2] == 0);
  v[2] = 7;
  CHECK(v.pop_back() == Status::kOk);
  CHECK(v.resize(3) == Status::kOk);
  CHECK(v[2] == 0);  // re-grown items are value-initialised
  v.clear();
  CHECK(v.empty());
  CHECK(decltype(v)::capacity() == 4);
}
