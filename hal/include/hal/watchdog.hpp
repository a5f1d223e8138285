// Watchdog: tells the supervisor (systemd) that the loop is alive. Linux: sd_notify READY=1,
// WATCHDOG=1, STATUS=...; sim: counts kicks. Callers: the firmware loop (kick, rate-limited by
// the implementation) and the app (ready, status text from the stats thread).
#pragma once

#include "core/status.hpp"

namespace hal {

class Watchdog {
 public:
  Watchdog() = default;
  Watchdog(const Watchdog&) = delete;
  Watchdog& operator=(const Watchdog&) = delete;
  virtual ~Watchdog() = default;

  [[nodiscard]] virtual core::Status ready() noexcept = 0;
  [[nodiscard]] virtual core::Status kick() noexcept = 0;
  /// Free-form one-line status; `text` is NUL-terminated and short (< 128 bytes).
  [[nodiscard]] virtual core::Status status(const char* text) noexcept = 0;
};

}  // namespace hal
