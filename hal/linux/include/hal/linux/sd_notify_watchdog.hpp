// SdNotifyWatchdog: systemd's notify protocol (READY=1, WATCHDOG=1, STATUS=...) via sd_notify.
// Without NOTIFY_SOCKET (not started by systemd) every call is a cheap no-op returning kOk.
// Kicks are rate-limited to half of WATCHDOG_USEC so the loop may call kick() every cycle.
// Callers: gaplessd. Cost: one sendmsg per accepted call.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"
#include "hal/watchdog.hpp"

namespace hal::linux {

class SdNotifyWatchdog final : public Watchdog {
 public:
  /// Reads WATCHDOG_USEC from the environment (configure phase).
  explicit SdNotifyWatchdog(Clock& clock) noexcept;

  [[nodiscard]] core::Status ready() noexcept override;
  [[nodiscard]] core::Status kick() noexcept override;
  [[nodiscard]] core::Status status(const char* text) noexcept override;

  /// 0 when systemd asked for no watchdog.
  [[nodiscard]] std::uint64_t watchdog_period_us() const noexcept { return watchdog_us_; }
  [[nodiscard]] std::uint64_t kicks_sent() const noexcept { return kicks_sent_; }

 private:
  Clock& clock_;
  std::uint64_t watchdog_us_ = 0;
  std::uint64_t min_interval_us_ = 0;
  std::uint64_t last_kick_us_ = 0;
  std::uint64_t kicks_sent_ = 0;
  bool kicked_once_ = false;
};

}  // namespace hal::linux
