// FixedVector<T, N>: a vector with capacity fixed at compile time and storage inline.
// push_back reports kFull instead of growing (ETL style). Callers: core, hal, firmware.
// Cost: O(1) push/pop, O(n) erase; no heap, no exceptions. T must be default-constructible.
#pragma once

#include <array>
#include <cstddef>

#include "core/status.hpp"

namespace core {

template <typename T, std::size_t N>
class FixedVector {
 public:
  using value_type = T;
  using iterator = T*;
  using const_iterator = const T*;

  static constexpr std::size_t capacity() noexcept { return N; }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] bool empty() const noexcept { return size_ == 0; }
  [[nodiscard]] bool full() const noexcept { return size_ == N; }

  /// Appends a copy; kFull (and nothing stored) when at capacity.
  [[nodiscard]] Status push_back(const T& v) noexcept {
    if (size_ == N) {
      return Status::kFull;
    }
    items_[size_++] = v;
    return Status::kOk;
  }

  /// Removes the last item; kNoData when empty.
  [[nodiscard]] Status pop_back() noexcept {
    if (size_ == 0) {
      return Status::kNoData;
    }
    --size_;
    return Status::kOk;
  }

  /// Removes item i, keeping order; kInvalidArgument when i is out of range.
  [[nodiscard]] Status erase(std::size_t i) noexcept {
    if (i >= size_) {
      return Status::kInvalidArgument;
    }
    for (std::size_t k = i + 1; k < size_; ++k) {
      items_[k - 1] = items_[k];
    }
    --size_;
    return Status::kOk;
  }

  /// Sets the size; new items are value-initialised. kFull when n > N (size unchanged).
  [[nodiscard]] Status resize(std::size_t n) noexcept {
    if (n > N) {
      return Status::kFull;
    }
    for (std::size_t k = size_; k < n; ++k) {
      items_[k] = T{};
    }
    size_ = n;
    return Status::kOk;
  }

  void clear() noexcept { size_ = 0; }

  // Unchecked access, as std::vector; callers index below size().
  T& operator[](std::size_t i) noexcept { return items_[i]; }
  const T& operator[](std::size_t i) const noexcept { return items_[i]; }
  T& back() noexcept { return items_[size_ - 1]; }
  const T& back() const noexcept { return items_[size_ - 1]; }

  iterator begin() noexcept { return items_.data(); }
  iterator end() noexcept { return items_.data() + size_; }
  const_iterator begin() const noexcept { return items_.data(); }
  const_iterator end() const noexcept { return items_.data() + size_; }
  T* data() noexcept { return items_.data(); }
  const T* data() const noexcept { return items_.data(); }

 private:
  std::array<T, N> items_{};
  std::size_t size_ = 0;
};

}  // namespace core
