// UdpFrameSink: output marker frames (and, from the stats thread, stats and names messages) as
// UDP datagrams of the own wire protocol to one unicast or multicast target. Non-blocking
// (MSG_DONTWAIT): a full socket buffer is kFull, any other failure kIoError; both are counted.
// Callers: gaplessd's loop (publish, loop thread) and stats thread (publish_stats/names).
// Each of the two threads has its own encode buffer; sendto on one socket is thread-safe.
// Cost: one encode and one sendto per message; no heap after open().
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string>

#include "core/protocol/wire.hpp"
#include "hal/frame_sink.hpp"

namespace hal::linux {

struct UdpSinkConfig {
  std::string host;  // name or dotted quad; multicast groups allowed
  std::uint16_t port = 0;
  /// Local address/port to send from ("0.0.0.0", 0 = kernel's choice).
  std::string bind_address = "0.0.0.0";
  std::uint16_t bind_port = 0;
  int multicast_ttl = 1;            // 0 keeps datagrams on this host (tests)
  std::string multicast_interface;  // IP_MULTICAST_IF local address; empty = default route
  bool multicast_loop = true;       // deliver to receivers on this host too
};

class UdpFrameSink final : public FrameSink {
 public:
  UdpFrameSink() = default;
  ~UdpFrameSink() override;

  [[nodiscard]] core::Status open(const UdpSinkConfig& config, std::string& error);
  void close() noexcept;

  /// Loop thread.
  [[nodiscard]] core::Status publish(const core::MarkerFrame& frame) noexcept override;
  /// Stats thread (never concurrently with itself).
  [[nodiscard]] core::Status publish_stats(const core::protocol::StatsMessage& stats) noexcept;
  [[nodiscard]] core::Status publish_names(const core::protocol::MarkerName* names,
                                           std::size_t n) noexcept;

  [[nodiscard]] std::uint64_t sent() const noexcept {
    return sent_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint64_t send_failures() const noexcept {
    return send_failures_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint16_t local_port() const noexcept { return local_port_; }

 private:
  [[nodiscard]] core::Status send(const std::uint8_t* data, std::size_t len) noexcept;

  int fd_ = -1;
  std::uint16_t local_port_ = 0;
  std::array<std::uint8_t, 16> to_{};  // sockaddr_in, kept opaque to keep OS headers out
  std::atomic<std::uint64_t> sent_{0};
  std::atomic<std::uint64_t> send_failures_{0};
  std::array<std::uint8_t, core::protocol::kMaxMessageBytes> loop_buf_{};
  std::array<std::uint8_t, core::protocol::kMaxMessageBytes> stats_buf_{};
};

}  // namespace hal::linux
