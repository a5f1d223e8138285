#include "hal/linux/sd_notify_watchdog.hpp"

#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace hal::linux {

SdNotifyWatchdog::SdNotifyWatchdog(Clock& clock) noexcept : clock_(clock) {
  std::uint64_t usec = 0;
  // sd_watchdog_enabled > 0 only when WATCHDOG_USEC is set (and WATCHDOG_PID is ours or unset).
  if (sd_watchdog_enabled(0, &usec) > 0) {
    watchdog_us_ = usec;
    min_interval_us_ = usec / 2;
  }
  const char* name = std::getenv("NOTIFY_SOCKET");
  if (name == nullptr || name[0] == '\0') {
    return;
  }
  const std::size_t len = std::strlen(name);
  // A path ('/...') or an abstract name ('@...', the '@' standing for the leading NUL), as
  // sd_notify accepts; anything else (vsock:...) or a name too long is reported as an error.
  if ((name[0] != '/' && name[0] != '@') || len < 2 || len > sizeof addr_.sun_path) {
    open_failed_ = true;
    return;
  }
  addr_.sun_family = AF_UNIX;
  std::memcpy(addr_.sun_path, name, len);
  if (name[0] == '@') {
    addr_.sun_path[0] = '\0';
  }
  // Abstract names are exactly len bytes long (no terminator); paths may omit the NUL too.
  addr_len_ = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + len);
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  open_failed_ = fd_ < 0;
}

SdNotifyWatchdog::~SdNotifyWatchdog() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
}

SdNotifyWatchdog::Sent SdNotifyWatchdog::send(const char* msg, std::size_t len) noexcept {
  if (fd_ < 0) {
    return open_failed_ ? Sent::kError : Sent::kNone;
  }
  for (;;) {
    const ssize_t n = ::sendto(fd_, msg, len, MSG_DONTWAIT | MSG_NOSIGNAL,
                               reinterpret_cast<const sockaddr*>(&addr_), addr_len_);
    if (n >= 0) {
      return Sent::kSent;
    }
    if (errno == EINTR) {
      continue;
    }
    if (errno == EAGAIN || errno == EWOULDBLOCK) {
      // The receiver is not reading (its queue is full): dropping is what keeps the loop on time;
      // a stalled systemd then kills us by its watchdog, which is what it is for.
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return Sent::kDropped;
    }
    return Sent::kError;
  }
}

core::Status SdNotifyWatchdog::ready() noexcept {
  static constexpr char kMsg[] = "READY=1";
  return to_status(send(kMsg, sizeof kMsg - 1));
}

core::Status SdNotifyWatchdog::kick() noexcept {
  const std::uint64_t now = clock_.now_us();
  if (kicked_once_ && now - last_kick_us_ < min_interval_us_) {
    return core::Status::kOk;
  }
  static constexpr char kMsg[] = "WATCHDOG=1";
  const Sent s = send(kMsg, sizeof kMsg - 1);
  // A dropped kick is retried on the next call (one cheap failing sendto a cycle), not half a
  // period later, so a receiver that catches up sees the loop alive at once.
  if (s != Sent::kDropped) {
    kicked_once_ = true;
    last_kick_us_ = now;
  }
  if (s == Sent::kSent) {
    kicks_sent_.fetch_add(1, std::memory_order_relaxed);
  }
  return to_status(s);
}

core::Status SdNotifyWatchdog::status(const char* text) noexcept {
  char buf[160];
  const int n = std::snprintf(buf, sizeof buf, "STATUS=%s", text);
  if (n < 0) {
    return core::Status::kInvalidArgument;
  }
  const std::size_t len =
      static_cast<std::size_t>(n) < sizeof buf ? static_cast<std::size_t>(n) : sizeof buf - 1;
  return to_status(send(buf, len));
}

}  // namespace hal::linux
