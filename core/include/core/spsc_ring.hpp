// SpscRing<T, N>: lock-free single-producer/single-consumer ring with inline storage.
// A reader thread pushes validated frames; the loop thread pops them. N must be a power of two;
// one slot stays empty, so it holds N - 1 items. Cost: O(1), one copy of T per push and pop.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>

#include "core/status.hpp"

namespace core {

template <typename T, std::size_t N>
class SpscRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "SpscRing capacity must be a power of two");

 public:
  static constexpr std::size_t capacity() noexcept { return N - 1; }

  /// Producer side. kFull when the consumer is behind; the item is not stored.
  [[nodiscard]] Status push(const T& v) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t next = (head + 1) & (N - 1);
    if (next == tail_.load(std::memory_order_acquire)) {
      return Status::kFull;
    }
    items_[head] = v;
    head_.store(next, std::memory_order_release);
    return Status::kOk;
  }

  /// Consumer side. kNoData when empty.
  [[nodiscard]] Status pop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) {
      return Status::kNoData;
    }
    out = items_[tail];
    tail_.store((tail + 1) & (N - 1), std::memory_order_release);
    return Status::kOk;
  }

  /// Approximate when called concurrently; exact when both sides are quiet.
  [[nodiscard]] std::size_t size() const noexcept {
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    return (head - tail) & (N - 1);
  }

 private:
  std::array<T, N> items_{};
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

}  // namespace core
