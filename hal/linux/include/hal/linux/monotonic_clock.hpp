// MonotonicClock: CLOCK_MONOTONIC in µs, absolute-deadline sleep with clock_nanosleep, and
// CLOCK_THREAD_CPUTIME_ID for the calling thread's CPU time.
// Callers: gaplessd's loop. Cost: one vDSO call (now_us, thread_cpu_us) or one syscall
// (sleep_until; thread_cpu_us where the vDSO does not serve the CPU-time clock).
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace hal::linux {

class MonotonicClock final : public Clock {
 public:
  MonotonicClock() noexcept;
  [[nodiscard]] std::uint64_t now_us() noexcept override;
  [[nodiscard]] std::uint64_t thread_cpu_us() noexcept override;
  [[nodiscard]] core::Status sleep_until(std::uint64_t deadline_us) noexcept override;

 private:
  std::uint64_t epoch_ns_ = 0;  // CLOCK_MONOTONIC at construction, so now_us() starts near 0
};

}  // namespace hal::linux
