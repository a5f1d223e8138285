// SdNotifyWatchdog: systemd's notify protocol (READY=1, WATCHDOG=1, STATUS=...) over our own
// non-blocking AF_UNIX datagram socket, opened once at construction (configure phase) with the
// NOTIFY_SOCKET address (a path, or an abstract name starting with '@'). sd_notify itself would
// block in sendmsg once the receiver's queue is full (a stalled systemd), stalling the 200 Hz
// loop; here such a message is dropped and counted instead (MSG_DONTWAIT), never waited for.
// Without NOTIFY_SOCKET (not started by systemd) every call is a cheap no-op returning kOk.
// Kicks are rate-limited to half of WATCHDOG_USEC so the loop may call kick() every cycle.
// Callers: gaplessd (kick from the loop thread, status from the stats thread, ready from main).
// Cost: one non-blocking sendto per accepted call; no heap.
#pragma once

#include <sys/socket.h>
#include <sys/un.h>

#include <atomic>
#include <cstdint>

#include "hal/clock.hpp"
#include "hal/watchdog.hpp"

namespace hal::linux {

class SdNotifyWatchdog final : public Watchdog {
 public:
  /// Reads NOTIFY_SOCKET and WATCHDOG_USEC from the environment and opens the socket
  /// (configure phase).
  explicit SdNotifyWatchdog(Clock& clock) noexcept;
  ~SdNotifyWatchdog() override;
  SdNotifyWatchdog(const SdNotifyWatchdog&) = delete;
  SdNotifyWatchdog& operator=(const SdNotifyWatchdog&) = delete;

  /// kOk when sent, dropped (receiver full) or when there is no NOTIFY_SOCKET; kIoError when
  /// the send failed for another reason (or the socket could not be opened).
  [[nodiscard]] core::Status ready() noexcept override;
  /// Same results as ready(); loop thread only.
  [[nodiscard]] core::Status kick() noexcept override;
  [[nodiscard]] core::Status status(const char* text) noexcept override;

  /// 0 when systemd asked for no watchdog.
  [[nodiscard]] std::uint64_t watchdog_period_us() const noexcept { return watchdog_us_; }
  [[nodiscard]] std::uint64_t kicks_sent() const noexcept {
    return kicks_sent_.load(std::memory_order_relaxed);
  }
  /// Notifications (any kind) not sent because the receiver's queue was full.
  [[nodiscard]] std::uint64_t dropped() const noexcept {
    return dropped_.load(std::memory_order_relaxed);
  }
  /// True when NOTIFY_SOCKET named an address and the socket is open.
  [[nodiscard]] bool enabled() const noexcept { return fd_ >= 0; }

 private:
  enum class Sent { kSent, kDropped, kNone, kError };
  Sent send(const char* msg, std::size_t len) noexcept;
  static core::Status to_status(Sent s) noexcept {
    return s == Sent::kError ? core::Status::kIoError : core::Status::kOk;
  }

  Clock& clock_;
  sockaddr_un addr_{};
  socklen_t addr_len_ = 0;
  int fd_ = -1;
  bool open_failed_ = false;  // NOTIFY_SOCKET was set but unusable
  std::uint64_t watchdog_us_ = 0;
  std::uint64_t min_interval_us_ = 0;
  std::uint64_t last_kick_us_ = 0;  // loop thread only
  std::atomic<std::uint64_t> kicks_sent_{0};
  std::atomic<std::uint64_t> dropped_{0};
  bool kicked_once_ = false;  // loop thread only
};

}  // namespace hal::linux
