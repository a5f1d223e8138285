// Helpers for tests that run the daemon and the host tool as child processes on loopback:
// environment lookups, /bin/sh spawning and reaping, bounded waits, free loopback ports, whether
// a UDP port is bound (from /proc/net/udp). Callers: the end-to-end and probe tests. Header-only;
// failures are Catch2 REQUIREs. Units: ms.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>

extern char** environ;

namespace test_support {

inline std::string env(const char* name) {
  const char* v = std::getenv(name);
  REQUIRE(v != nullptr);
  return v;
}

inline pid_t spawn_sh(const std::string& cmd) {
  const std::string full = "exec " + cmd;
  const char* argv[] = {"/bin/sh", "-c", full.c_str(), nullptr};
  pid_t pid = 0;
  REQUIRE(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char* const*>(argv), environ) ==
          0);
  return pid;
}

inline int wait_exit(pid_t pid) {
  int st = 0;
  REQUIRE(::waitpid(pid, &st, 0) == pid);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// Whether a UDP socket is bound to 127.0.0.1:port (host's /proc, also under qemu-user).
inline bool udp_bound(std::uint16_t port) {
  char want[32];
  std::snprintf(want, sizeof want, "0100007F:%04X", port);
  return slurp("/proc/net/udp").find(want) != std::string::npos;
}

/// Whether port is free for UDP and TCP on 127.0.0.1 at this moment.
inline bool loopback_port_free(std::uint16_t port) {
  for (const int type : {SOCK_DGRAM, SOCK_STREAM}) {
    const int fd = ::socket(AF_INET, type, 0);
    REQUIRE(fd >= 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    sa.sin_port = htons(port);
    const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0;
    ::close(fd);
    if (!ok) {
      return false;
    }
  }
  return true;
}

/// A loopback port that is free now and that the kernel will not hand to anyone's unbound
/// socket while the test runs: it lies below the ephemeral range (Linux default 32768-60999),
/// so only an explicit bind can take it. Each test process draws from its own block of 16
/// (chosen by pid) and walks on into the next blocks, so tests running side by side (ctest -j)
/// do not pick the same port; a port found taken is skipped. (A port from the kernel, bind to 0
/// and close, can be handed to another process's socket before the daemon binds it.)
inline std::uint16_t free_port() {
  constexpr unsigned kFirst = 20000;
  constexpr unsigned kBlocks = 750;  // 20000 .. 31999
  constexpr unsigned kBlock = 16;
  constexpr unsigned kSpan = kBlocks * kBlock;
  static unsigned next = 0;  // this process's ports handed out or skipped so far
  const unsigned start = (static_cast<unsigned>(::getpid()) % kBlocks) * kBlock;
  for (unsigned tries = 0; tries < kSpan; ++tries) {
    const auto p = static_cast<std::uint16_t>(kFirst + (start + next++) % kSpan);
    if (loopback_port_free(p)) {
      return p;
    }
  }
  FAIL("no free loopback port in 20000-31999");
  return 0;
}

inline bool wait_until(const std::function<bool()>& pred, int bound_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(bound_ms);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

}  // namespace test_support
