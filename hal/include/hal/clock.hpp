// Clock: monotonic time in µs and an absolute-deadline sleep. Linux: CLOCK_MONOTONIC with
// clock_nanosleep(TIMER_ABSTIME). Sim: a virtual clock that jumps to the deadline.
// Callers: the firmware loop. Cost: one syscall (Linux) or none (sim).
#pragma once

#include <cstdint>

#include "core/status.hpp"

namespace hal {

class Clock {
 public:
  Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;
  virtual ~Clock() = default;

  /// Monotonic time, µs since an arbitrary epoch fixed at construction.
  [[nodiscard]] virtual std::uint64_t now_us() noexcept = 0;
  /// Sleeps until now_us() >= deadline_us (returns at once if already past).
  [[nodiscard]] virtual core::Status sleep_until(std::uint64_t deadline_us) noexcept = 0;
};

}  // namespace hal
