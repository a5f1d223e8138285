// VirtualClock: simulated time. sleep_until jumps straight to the deadline; tests and the
// simulator may also advance time by hand: advance_us models work (wall and CPU time both
// advance, e.g. a slow step), stall_us models the thread not running (wall time only, e.g.
// preemption). Reads cost wall and CPU time alike; sleeping and wake latency cost wall only.
// Callers: hal_sim users, loop tests, `gapless sim`. Cost: none.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace hal::sim {

class VirtualClock final : public Clock {
 public:
  explicit VirtualClock(std::uint64_t start_us = 0) noexcept : now_us_(start_us) {}

  [[nodiscard]] std::uint64_t now_us() noexcept override;
  [[nodiscard]] std::uint64_t thread_cpu_us() noexcept override { return cpu_us_; }
  [[nodiscard]] core::Status sleep_until(std::uint64_t deadline_us) noexcept override;

  void advance_us(std::uint64_t dt_us) noexcept {
    now_us_ += dt_us;
    cpu_us_ += dt_us;
  }
  void stall_us(std::uint64_t dt_us) noexcept { now_us_ += dt_us; }
  void set_us(std::uint64_t t_us) noexcept { now_us_ = t_us; }
  /// Added to time on every now_us() call: models the cost of the code between two readings.
  void set_cost_per_read_us(std::uint64_t us) noexcept { cost_per_read_us_ = us; }
  /// Added on every wake-up: models scheduler latency.
  void set_wake_latency_us(std::uint64_t us) noexcept { wake_latency_us_ = us; }

 private:
  std::uint64_t now_us_ = 0;
  std::uint64_t cpu_us_ = 0;
  std::uint64_t cost_per_read_us_ = 0;
  std::uint64_t wake_latency_us_ = 0;
};

}  // namespace hal::sim
