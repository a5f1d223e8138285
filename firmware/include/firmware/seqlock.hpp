// Seqlock<T>: one writer publishes a trivially copyable T (the loop's stats) that readers copy
// without ever blocking the writer. The payload lives in relaxed atomic words, so a torn read
// is detected by the sequence number and retried, and there is no data race in the C++ sense.
// Callers: the loop thread (store, via a CycleObserver) and the stats thread (load).
// Cost: store = 2 + sizeof(T)/8 relaxed stores; load retries only while a store is under way.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace firmware {

template <typename T>
class Seqlock {
  static_assert(std::is_trivially_copyable_v<T>, "Seqlock payload must be trivially copyable");
  static constexpr std::size_t kWords = (sizeof(T) + 7) / 8;

 public:
  /// Single writer only.
  void store(const T& v) noexcept {
    std::array<std::uint64_t, kWords> w{};
    std::memcpy(w.data(), static_cast<const void*>(&v), sizeof(T));
    const std::uint64_t s = seq_.load(std::memory_order_relaxed);
    seq_.store(s + 1, std::memory_order_relaxed);  // odd: write in progress
    std::atomic_thread_fence(std::memory_order_release);
    for (std::size_t i = 0; i < kWords; ++i) {
      words_[i].store(w[i], std::memory_order_relaxed);
    }
    seq_.store(s + 2, std::memory_order_release);
  }

  /// Any number of readers. False when nothing was stored yet.
  [[nodiscard]] bool load(T& out) const noexcept {
    std::array<std::uint64_t, kWords> w{};
    for (;;) {
      const std::uint64_t s0 = seq_.load(std::memory_order_acquire);
      if (s0 == 0) {
        return false;
      }
      if ((s0 & 1U) != 0U) {
        continue;
      }
      for (std::size_t i = 0; i < kWords; ++i) {
        w[i] = words_[i].load(std::memory_order_relaxed);
      }
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s0) {
        break;
      }
    }
    std::memcpy(static_cast<void*>(&out), w.data(), sizeof(T));
    return true;
  }

  [[nodiscard]] std::uint64_t version() const noexcept {
    return seq_.load(std::memory_order_acquire) / 2U;
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

}  // namespace firmware
