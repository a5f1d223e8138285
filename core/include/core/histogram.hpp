// LogHistogram: counts of non-negative integer samples (µs) in power-of-two buckets:
// bucket 0 holds 0, bucket k holds [2^(k-1), 2^k), the last bucket everything above.
// Also exact count, sum, mean, min and max. Callers: loop stats (wake-up lateness, stage times).
// Cost: O(1) add, no heap.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace core {

class LogHistogram {
 public:
  static constexpr std::size_t kBuckets = 24;  // up to ~4 s at µs resolution, then overflow

  void add(std::uint64_t v) noexcept {
    ++counts_[bucket_of(v)];
    ++n_;
    sum_ += v;
    if (n_ == 1 || v < min_) {
      min_ = v;
    }
    if (v > max_) {
      max_ = v;
    }
  }

  [[nodiscard]] static std::size_t bucket_of(std::uint64_t v) noexcept {
    std::size_t b = 0;
    while (v != 0 && b + 1 < kBuckets) {
      v >>= 1U;
      ++b;
    }
    return b;
  }
  /// Smallest value that falls into bucket b's upper neighbour (the bucket's exclusive bound).
  [[nodiscard]] static std::uint64_t upper_bound(std::size_t b) noexcept {
    return b == 0 ? 1U : (std::uint64_t{1} << b);
  }

  /// Upper bound of the bucket holding quantile q (0..1); 0 when empty.
  [[nodiscard]] std::uint64_t quantile_upper_bound(double q) const noexcept {
    if (n_ == 0) {
      return 0;
    }
    const auto target = static_cast<std::uint64_t>(q * static_cast<double>(n_));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBuckets; ++b) {
      seen += counts_[b];
      if (seen > target || seen == n_) {
        return upper_bound(b);
      }
    }
    return upper_bound(kBuckets - 1);
  }

  [[nodiscard]] std::uint64_t count() const noexcept { return n_; }
  [[nodiscard]] std::uint64_t max() const noexcept { return max_; }
  /// Smallest sample; 0 when empty.
  [[nodiscard]] std::uint64_t min() const noexcept { return min_; }
  /// Exact mean of the samples; 0 when empty.
  [[nodiscard]] double mean() const noexcept {
    return n_ == 0 ? 0.0 : static_cast<double>(sum_) / static_cast<double>(n_);
  }
  [[nodiscard]] std::uint64_t sum() const noexcept { return sum_; }
  [[nodiscard]] std::uint64_t bucket(std::size_t b) const noexcept { return counts_[b]; }
  void reset() noexcept { *this = LogHistogram{}; }

 private:
  std::array<std::uint64_t, kBuckets> counts_{};
  std::uint64_t n_ = 0;
  std::uint64_t sum_ = 0;
  std::uint64_t max_ = 0;
  std::uint64_t min_ = 0;
};

}  // namespace core
