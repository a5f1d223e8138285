#include <catch2/catch.hpp>

#include "core/histogram.hpp"

using core::LogHistogram;

TEST_CASE("log histogram buckets are powers of two") {
  CHECK(LogHistogram::bucket_of(0) == 0);
  CHECK(LogHistogram::bucket_of(1) == 1);
  CHECK(LogHistogram::bucket_of(2) == 2);
  CHECK(LogHistogram::bucket_of(3) == 2);
  CHECK(LogHistogram::bucket_of(4) == 3);
  CHECK(LogHistogram::bucket_of(1023) == 10);
  CHECK(LogHistogram::bucket_of(~0ULL) == LogHistogram::kBuckets - 1);
}

TEST_CASE("log histogram quantiles, max and sum") {
  LogHistogram h;
  CHECK(h.quantile_upper_bound(0.5) == 0);
  for (int i = 0; i < 99; ++i) {
    h.add(10);  // bucket [8,16)
  }
  h.add(5000);  // bucket [4096, 8192)
  CHECK(h.count() == 100);
  CHECK(h.max() == 5000);
  CHECK(h.sum() == 99 * 10 + 5000);
  CHECK(h.quantile_upper_bound(0.5) == 16);
  CHECK(h.quantile_upper_bound(0.98) == 16);
  CHECK(h.quantile_upper_bound(0.999) == 8192);
  h.reset();
  CHECK(h.count() == 0);
}
