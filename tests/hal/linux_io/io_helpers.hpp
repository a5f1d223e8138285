// Helpers for the Linux I/O tests: loopback UDP sockets, frames, waiting with a bound.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/protocol/wire.hpp"
#include "core/types.hpp"
#include "hal/frame_source.hpp"

namespace io_test {

/// A UDP socket bound to `addr`:0 (or a given port).
struct UdpPeer {
  int fd = -1;
  std::uint16_t port = 0;
  explicit UdpPeer(const char* addr = "127.0.0.1", std::uint16_t want_port = 0) {
    fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    sa.sin_port = htons(want_port);
    inet_pton(AF_INET, addr, &sa.sin_addr);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0) {
      ::close(fd);
      fd = -1;
      return;
    }
    socklen_t len = sizeof sa;
    getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len);
    port = ntohs(sa.sin_port);
    const int big = 4 << 20;
    setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  }
  ~UdpPeer() {
    if (fd >= 0) {
      ::close(fd);
    }
  }
  UdpPeer(const UdpPeer&) = delete;
  UdpPeer& operator=(const UdpPeer&) = delete;
  bool send_to(const std::uint8_t* data, std::size_t n, std::uint16_t to_port,
               const char* to_addr = "127.0.0.1") const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(to_port);
    inet_pton(AF_INET, to_addr, &to.sin_addr);
    return ::sendto(fd, data, n, 0, reinterpret_cast<sockaddr*>(&to), sizeof to) ==
           static_cast<ssize_t>(n);
  }
  /// One datagram, waiting up to timeout_ms; empty on timeout.
  std::vector<std::uint8_t> recv(int timeout_ms = 2000) const {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) {
      return {};
    }
    std::vector<std::uint8_t> b(70000);
    const ssize_t n = ::recv(fd, b.data(), b.size(), 0);
    b.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return b;
  }
};

inline core::PointFrame make_frame(std::uint64_t number, std::size_t points) {
  core::PointFrame f;
  f.frame_number = number;
  f.stamp_us = number * 5000U;
  for (std::size_t i = 0; i < points; ++i) {
    core::Point p;
    p.pos_mm = core::Vec3f(static_cast<float>(number), static_cast<float>(i), 1000.0F);
    p.source_id = static_cast<std::uint32_t>(i + 1);
    p.residual_mm = 0.25F;
    (void)f.points.push_back(p);
  }
  return f;
}

inline std::vector<std::uint8_t> encode(const core::PointFrame& f) {
  std::vector<std::uint8_t> b(core::protocol::kMaxMessageBytes);
  std::size_t n = 0;
  (void)core::protocol::encode_points(f, b.data(), b.size(), n);
  b.resize(n);
  return b;
}

/// Waits until pred() or the bound passes (a liveness bound, not a timing assertion).
inline bool wait_for(const std::function<bool()>& pred, int bound_ms = 5000) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(bound_ms);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

/// Polls a source continuously on its own thread, as the loop would, keeping every frame.
class Consumer {
 public:
  explicit Consumer(hal::FrameSource& s) : source_(s), thread_([this] { run(); }) {}
  ~Consumer() {
    stop_ = true;
    thread_.join();
  }
  Consumer(const Consumer&) = delete;
  Consumer& operator=(const Consumer&) = delete;
  std::size_t size() {
    std::lock_guard<std::mutex> g(m_);
    return got_.size();
  }
  std::vector<core::PointFrame> frames() {
    std::lock_guard<std::mutex> g(m_);
    return got_;
  }
  /// Waits (bounded) until at least `n` frames arrived, then returns them all.
  std::vector<core::PointFrame> wait(std::size_t n, int bound_ms = 5000) {
    wait_for([&] { return size() >= n; }, bound_ms);
    return frames();
  }

 private:
  void run() {
    core::PointFrame f;
    while (!stop_) {
      bool any = false;
      while (source_.poll(f) == core::Status::kOk) {
        std::lock_guard<std::mutex> g(m_);
        got_.push_back(f);
        any = true;
      }
      if (!any) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
  }
  hal::FrameSource& source_;
  std::mutex m_;
  std::vector<core::PointFrame> got_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace io_test
