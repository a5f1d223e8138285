// SdNotifyWatchdog through a real Unix datagram socket named by NOTIFY_SOCKET (what systemd
// does): READY=1, STATUS=..., WATCHDOG=1 rate-limited to half of WATCHDOG_USEC (virtual time);
// abstract '@' names; a receiver that never reads makes notifications drop, never block.
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstddef>
#include <cstring>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <string>
#include <thread>

#include "hal/linux/sd_notify_watchdog.hpp"
#include "hal/sim/virtual_clock.hpp"

using core::Status;

namespace {
struct NotifySocket {
  int fd = -1;
  std::string dir;
  std::string path;
  /// abstract = true: an abstract name (NOTIFY_SOCKET "@..."), no file.
  explicit NotifySocket(bool abstract = false) {
    if (abstract) {
      path = "@gapless-notify-" + std::to_string(getpid());
      fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
      REQUIRE(fd >= 0);
      sockaddr_un sa{};
      sa.sun_family = AF_UNIX;
      std::memcpy(sa.sun_path + 1, path.c_str() + 1, path.size() - 1);
      const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path.size());
      REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&sa), len) == 0);
      return;
    }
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
    if (!dir.empty()) {
      ::unlink(path.c_str());
      ::rmdir(dir.c_str());
    }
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

TEST_CASE("sd_notify: an abstract NOTIFY_SOCKET name ('@...') is reached") {
  NotifySocket sock(true);
  setenv("NOTIFY_SOCKET", sock.path.c_str(), 1);
  unsetenv("WATCHDOG_USEC");
  hal::sim::VirtualClock clock(0);
  hal::linux::SdNotifyWatchdog w(clock);
  CHECK(w.enabled());
  REQUIRE(w.ready() == Status::kOk);
  CHECK(sock.next() == "READY=1");
  REQUIRE(w.status("abstract") == Status::kOk);
  CHECK(sock.next() == "STATUS=abstract");
  CHECK(w.dropped() == 0);
  unsetenv("NOTIFY_SOCKET");
}

TEST_CASE("sd_notify: a receiver that never reads drops notifications, the calls never block") {
  NotifySocket sock;  // bound, never read while the kicks run
  setenv("NOTIFY_SOCKET", sock.path.c_str(), 1);
  unsetenv("WATCHDOG_USEC");  // no rate limit: every kick is a send
  unsetenv("WATCHDOG_PID");
  hal::sim::VirtualClock clock(0);
  hal::linux::SdNotifyWatchdog w(clock);
  REQUIRE(w.enabled());
  constexpr std::uint64_t kKicks = 5000;
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> errors{0};
  // On a thread so that a blocking send fails the test instead of hanging it: the receiver's
  // queue (net.unix.max_dgram_qlen, 10 by default) fills after a few kicks.
  std::thread t([&] {
    for (std::uint64_t i = 0; i < kKicks; ++i) {
      clock.advance_us(5000);
      if (w.kick() != Status::kOk) {
        errors.fetch_add(1);
      }
      if (w.status("still here") != Status::kOk) {
        errors.fetch_add(1);
      }
    }
    done.store(true);
  });
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!done.load() && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!done.load()) {
    t.detach();  // blocked in a send: leave it, the process exits with the failure
    FAIL("kick()/status() blocked on a receiver that does not read");
  }
  t.join();
  CHECK(errors.load() == 0);
  CHECK(w.dropped() > 0);
  CHECK(w.kicks_sent() > 0);
  CHECK(w.kicks_sent() < kKicks);
  // Every kick not sent was dropped (no errors); statuses may be dropped too.
  CHECK(w.dropped() >= kKicks - w.kicks_sent());
  CHECK(w.dropped() <= 2 * kKicks - w.kicks_sent());
  // The queued messages are intact and readable once the receiver reads again.
  const std::string first = sock.next();
  CHECK((first == "WATCHDOG=1" || first == "STATUS=still here"));
  unsetenv("NOTIFY_SOCKET");
}
