// UdpFrameSource: input points frames from UDP datagrams of the own wire protocol, one message
// per datagram, unicast or multicast (IP_ADD_MEMBERSHIP on a chosen interface). A sender
// allowlist is checked before decoding: by default only the configured sender(s) are accepted.
// The reader thread blocks in poll()/recvfrom (50 ms timeout to notice stop) into a
// preallocated buffer; oversize datagrams are detected with MSG_TRUNC and counted malformed.
// Callers: gaplessd (composition root: open, start; loop: poll; stats thread: counters).
// Cost per datagram: one recvfrom, one decode; no heap after start().
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/protocol/wire.hpp"
#include "hal/linux/ipv4.hpp"
#include "hal/linux/reader_frame_source.hpp"

namespace hal::linux {

struct UdpSourceConfig {
  std::string bind_address = "0.0.0.0";
  std::uint16_t port = 0;  // 0 = ephemeral (tests); see local_port()
  /// Multicast group to join ("239.255.42.100"); empty = unicast.
  std::string multicast_group;
  /// Local interface address the group is joined on ("0.0.0.0" = kernel's choice).
  std::string multicast_interface = "0.0.0.0";
  /// Senders accepted: "a.b.c.d" (any port) or "a.b.c.d:port". Empty and !allow_any = nothing.
  std::vector<std::string> allow;
  bool allow_any = false;
  int receive_buffer_bytes = 0;  // SO_RCVBUF; 0 = kernel default
};

class UdpFrameSource final : public ReaderFrameSource {
 public:
  static constexpr std::size_t kMaxAllow = 16;

  UdpFrameSource() = default;
  ~UdpFrameSource() override;

  /// Creates, binds and (if asked) joins; `error` names the field and the OS's reason.
  [[nodiscard]] core::Status open(const UdpSourceConfig& config, std::string& error);
  void close() noexcept;
  /// The bound port (useful when the config asked for port 0).
  [[nodiscard]] std::uint16_t local_port() const noexcept { return local_port_; }

 protected:
  void read_loop() noexcept override;
  [[nodiscard]] bool is_open() const noexcept override { return fd_ >= 0; }

 private:
  [[nodiscard]] bool allowed(std::uint32_t addr, std::uint16_t port) const noexcept;

  int fd_ = -1;
  std::uint16_t local_port_ = 0;
  bool allow_any_ = false;
  std::size_t allow_n_ = 0;
  std::array<Ipv4Endpoint, kMaxAllow> allow_{};
  // One byte more than the largest message, so that an oversize datagram is noticed even where
  // MSG_TRUNC is not honoured.
  std::array<std::uint8_t, core::protocol::kMaxMessageBytes + 1> buf_{};
};

}  // namespace hal::linux
