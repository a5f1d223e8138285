// Clock: monotonic time in µs, the calling thread's CPU time in µs, and an absolute-deadline
// sleep. Linux: CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME), CLOCK_THREAD_CPUTIME_ID.
// Sim: a virtual clock that jumps to the deadline. The loop reads both times around its
// processing: wall time well above CPU time means the thread was not running (preempted, or
// the machine stalled it), not that the processing was slow.
// Callers: the firmware loop. Cost: one vDSO call or syscall (Linux) or none (sim).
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
  /// CPU time the calling thread has run, µs since an arbitrary origin (only differences
  /// between two calls on the same thread mean anything).
  [[nodiscard]] virtual std::uint64_t thread_cpu_us() noexcept = 0;
  /// Sleeps until now_us() >= deadline_us (returns at once if already past).
  [[nodiscard]] virtual core::Status sleep_until(std::uint64_t deadline_us) noexcept = 0;
};

}  // namespace hal
