#include "hal/linux/sd_notify_watchdog.hpp"

#include <systemd/sd-daemon.h>

#include <cstdio>

namespace hal::linux {

SdNotifyWatchdog::SdNotifyWatchdog(Clock& clock) noexcept : clock_(clock) {
  std::uint64_t usec = 0;
  // sd_watchdog_enabled > 0 only when WATCHDOG_USEC is set (and WATCHDOG_PID is ours or unset).
  if (sd_watchdog_enabled(0, &usec) > 0) {
    watchdog_us_ = usec;
    min_interval_us_ = usec / 2;
  }
}

core::Status SdNotifyWatchdog::ready() noexcept {
  return sd_notify(0, "READY=1") >= 0 ? core::Status::kOk : core::Status::kIoError;
}

core::Status SdNotifyWatchdog::kick() noexcept {
  const std::uint64_t now = clock_.now_us();
  if (kicked_once_ && now - last_kick_us_ < min_interval_us_) {
    return core::Status::kOk;
  }
  kicked_once_ = true;
  last_kick_us_ = now;
  if (sd_notify(0, "WATCHDOG=1") < 0) {
    return core::Status::kIoError;
  }
  ++kicks_sent_;
  return core::Status::kOk;
}

core::Status SdNotifyWatchdog::status(const char* text) noexcept {
  char buf[160];
  const int n = std::snprintf(buf, sizeof buf, "STATUS=%s", text);
  if (n < 0) {
    return core::Status::kInvalidArgument;
  }
  return sd_notify(0, buf) >= 0 ? core::Status::kOk : core::Status::kIoError;
}

}  // namespace hal::linux
