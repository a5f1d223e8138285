// SdNotifyWatchdog through a real Unix datagram socket named by NOTIFY_SOCKET (what systemd
// does): READY=1, STATUS=..., WATCHDOG=1 rate-limited to half of WATCHDOG_USEC (virtual time).
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <string>

#include "hal/linux/sd_notify_watchdog.hpp"
#include "hal/sim/virtual_clock.hpp"

using core::Status;

namespace {
struct NotifySocket {
  int fd = -1;
  std::string dir;
  std::string path;
  NotifySocket() {
    char tmpl[] = "/tmp/gapless-notify-XXXXXX";
    const char* d = mkdtemp(tmpl);
    REQUIRE(d != nullptr);
    dir = d;
    path = dir + "/notify";
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    REQUIRE(fd >= 0);
    sockaddr_un sa{};
    sa.sun_family = AF_UNIX;
    std::snprintf(sa.sun_path, sizeof sa.sun_path, "%s", path.c_str());
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0);
  }
  ~NotifySocket() {
    ::close(fd);
    ::unlink(path.c_str());
    ::rmdir(dir.c_str());
  }
  /// The next message, or "" if none is queued.
  std::string next() const {
    char buf[512];
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    return n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string();
  }
};
}  // namespace

TEST_CASE("sd_notify: READY, STATUS and rate-limited WATCHDOG reach NOTIFY_SOCKET") {
  NotifySocket sock;
  setenv("NOTIFY_SOCKET", sock.path.c_str(), 1);
  setenv("WATCHDOG_USEC", "1000000", 1);
  setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  hal::sim::VirtualClock clock(0);
  hal::linux::SdNotifyWatchdog w(clock);
  CHECK(w.watchdog_period_us() == 1000000);

  REQUIRE(w.ready() == Status::kOk);
  CHECK(sock.next() == "READY=1");
  REQUIRE(w.status("tracking 39 markers") == Status::kOk);
  CHECK(sock.next() == "STATUS=tracking 39 markers");

  REQUIRE(w.kick() == Status::kOk);  // first kick always goes out
  CHECK(sock.next() == "WATCHDOG=1");
  for (std::uint64_t t = 5000; t < 500000; t += 5000) {  // the loop kicks every 5 ms
    clock.set_us(t);
    REQUIRE(w.kick() == Status::kOk);
  }
  CHECK(sock.next().empty());  // rate-limited: nothing within half the period
  clock.set_us(500000);
  REQUIRE(w.kick() == Status::kOk);
  CHECK(sock.next() == "WATCHDOG=1");
  clock.set_us(505000);
  REQUIRE(w.kick() == Status::kOk);
  CHECK(sock.next().empty());
  CHECK(w.kicks_sent() == 2);
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  unsetenv("WATCHDOG_PID");
}

TEST_CASE("sd_notify: a WATCHDOG_PID of another process disables the watchdog") {
  NotifySocket sock;
  setenv("NOTIFY_SOCKET", sock.path.c_str(), 1);
  setenv("WATCHDOG_USEC", "1000000", 1);
  setenv("WATCHDOG_PID", "1", 1);
  hal::sim::VirtualClock clock(0);
  hal::linux::SdNotifyWatchdog w(clock);
  CHECK(w.watchdog_period_us() == 0);
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  unsetenv("WATCHDOG_PID");
}
