#include "hal/sim/virtual_clock.hpp"

namespace hal::sim {

std::uint64_t VirtualClock::now_us() noexcept {
  const std::uint64_t t = now_us_;
  now_us_ += cost_per_read_us_;
  cpu_us_ += cost_per_read_us_;
  return t;
}

core::Status VirtualClock::sleep_until(std::uint64_t deadline_us) noexcept {
  if (deadline_us > now_us_) {
    now_us_ = deadline_us;
  }
  now_us_ += wake_latency_us_;
  return core::Status::kOk;
}

}  // namespace hal::sim
