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

TEST_CASE("log histogram min and mean are exact; empty is 0") {
  LogHistogram h;
  CHECK(h.min() == 0);
  CHECK(h.mean() == 0.0);
  h.add(7);
  CHECK(h.min() == 7);
  CHECK(h.mean() == 7.0);
  h.add(3);
  h.add(20);
  h.add(0);
  CHECK(h.min() == 0);
  CHECK(h.max() == 20);
  CHECK(h.mean() == Approx(7.5));
  CHECK(h.quantile_upper_bound(0.5) == 8);  // 0, 3, 7, 20: the median is in [4, 8)
  h.reset();
  h.add(12);
  CHECK(h.min() == 12);  // reset forgets the old minimum
}
