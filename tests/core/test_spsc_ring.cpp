#include <catch2/catch.hpp>
#include <cstdint>
#include <thread>

#include "alloc_counter.hpp"
#include "core/spsc_ring.hpp"

using core::SpscRing;
using core::Status;

TEST_CASE("SpscRing holds N-1 items, FIFO, reports full and empty") {
  SpscRing<int, 4> r;
  int out = -1;
  CHECK(r.pop(out) == Status::kNoData);
  CHECK(r.push(1) == Status::kOk);
  CHECK(r.push(2) == Status::kOk);
  CHECK(r.push(3) == Status::kOk);
  CHECK(r.push(4) == Status::kFull);
  CHECK(r.size() == 3);
  CHECK(r.pop(out) == Status::kOk);
  CHECK(out == 1);
  CHECK(r.push(5) == Status::kOk);
  for (int want : {2, 3, 5}) {
    CHECK(r.pop(out) == Status::kOk);
    CHECK(out == want);
  }
  CHECK(r.pop(out) == Status::kNoData);
}

TEST_CASE("SpscRing across two threads delivers every item in order, without allocating") {
  static SpscRing<std::uint32_t, 64> r;
  constexpr std::uint32_t kN = 50000;
  // Both sides yield when they cannot make progress: a pure spin starves the other thread on a
  // busy 2-core machine, and under qemu-user it can block the emulator's exclusive sections.
  std::thread producer([] {
    for (std::uint32_t i = 1; i <= kN;) {
      if (r.push(i) == Status::kOk) {
        ++i;
      } else {
        std::this_thread::yield();
      }
    }
  });
  alloc_counter::arm();
  std::uint32_t expect = 1;
  bool in_order = true;
  while (expect <= kN) {
    std::uint32_t v = 0;
    if (r.pop(v) == Status::kOk) {
      in_order = in_order && (v == expect);
      ++expect;
    } else {
      std::this_thread::yield();
    }
  }
  const auto allocs = alloc_counter::disarm();
  producer.join();
  CHECK(in_order);
  CHECK(allocs == 0);
}
