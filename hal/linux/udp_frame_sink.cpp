#include "hal/linux/udp_frame_sink.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "hal/linux/ipv4.hpp"

namespace hal::linux {

static_assert(sizeof(sockaddr_in) == 16, "sockaddr_in storage");

UdpFrameSink::~UdpFrameSink() {
  close();
}

core::Status UdpFrameSink::open(const UdpSinkConfig& config, std::string& error) {
  close();
  std::uint32_t target = 0;
  std::string why;
  if (!resolve_ipv4(config.host, target, why)) {
    error = "udp.host: " + why;
    return core::Status::kInvalidArgument;
  }
  if (config.port == 0) {
    error = "udp.port: expected 1..65535, found 0";
    return core::Status::kInvalidArgument;
  }
  std::uint32_t local = 0;
  if (!parse_ipv4(config.bind_address, local)) {
    error = "udp.bind: expected a dotted IPv4 address, found '" + config.bind_address + "'";
    return core::Status::kInvalidArgument;
  }
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    error = std::string("udp: socket: ") + std::strerror(errno);
    return core::Status::kIoError;
  }
  sockaddr_in la{};
  la.sin_family = AF_INET;
  la.sin_port = htons(config.bind_port);
  la.sin_addr.s_addr = htonl(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&la), sizeof la) != 0) {
    error = "udp: bind " + config.bind_address + ":" + std::to_string(config.bind_port) + ": " +
            std::strerror(errno);
    close();
    return core::Status::kIoError;
  }
  socklen_t len = sizeof la;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&la), &len) == 0) {
    local_port_ = ntohs(la.sin_port);
  }
  if (is_multicast(target)) {
    if (config.multicast_ttl < 0 || config.multicast_ttl > 255) {
      error = "udp.multicast_ttl: expected 0..255, found " + std::to_string(config.multicast_ttl);
      close();
      return core::Status::kInvalidArgument;
    }
    const auto ttl = static_cast<unsigned char>(config.multicast_ttl);
    const auto loop = static_cast<unsigned char>(config.multicast_loop ? 1 : 0);
    if (::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl) != 0 ||
        ::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop) != 0) {
      error = std::string("udp: multicast ttl/loop: ") + std::strerror(errno);
      close();
      return core::Status::kIoError;
    }
    if (!config.multicast_interface.empty()) {
      std::uint32_t ifa = 0;
      if (!parse_ipv4(config.multicast_interface, ifa)) {
        error = "udp.multicast_interface: expected a dotted IPv4 address, found '" +
                config.multicast_interface + "'";
        close();
        return core::Status::kInvalidArgument;
      }
      in_addr a{};
      a.s_addr = htonl(ifa);
      if (::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_IF, &a, sizeof a) != 0) {
        error = "udp: IP_MULTICAST_IF " + config.multicast_interface + ": " + std::strerror(errno);
        close();
        return core::Status::kIoError;
      }
    }
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(config.port);
  to.sin_addr.s_addr = htonl(target);
  std::memcpy(to_.data(), &to, sizeof to);
  return core::Status::kOk;
}

void UdpFrameSink::close() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

core::Status UdpFrameSink::send(const std::uint8_t* data, std::size_t len) noexcept {
  if (fd_ < 0) {
    send_failures_.fetch_add(1, std::memory_order_relaxed);
    return core::Status::kNotReady;
  }
  const ssize_t n = ::sendto(fd_, data, len, MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(to_.data()), sizeof(sockaddr_in));
  if (n == static_cast<ssize_t>(len)) {
    sent_.fetch_add(1, std::memory_order_relaxed);
    return core::Status::kOk;
  }
  send_failures_.fetch_add(1, std::memory_order_relaxed);
  return (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == ENOBUFS))
             ? core::Status::kFull
             : core::Status::kIoError;
}

core::Status UdpFrameSink::publish(const core::MarkerFrame& frame) noexcept {
  std::size_t n = 0;
  const core::Status s =
      core::protocol::encode_markers(frame, loop_buf_.data(), loop_buf_.size(), n);
  if (s != core::Status::kOk) {
    send_failures_.fetch_add(1, std::memory_order_relaxed);
    return s;
  }
  return send(loop_buf_.data(), n);
}

core::Status UdpFrameSink::publish_stats(const core::protocol::StatsMessage& stats) noexcept {
  std::size_t n = 0;
  const core::Status s =
      core::protocol::encode_stats(stats, stats_buf_.data(), stats_buf_.size(), n);
  if (s != core::Status::kOk) {
    return s;
  }
  return send(stats_buf_.data(), n);
}

core::Status UdpFrameSink::publish_names(const core::protocol::MarkerName* names,
                                         std::size_t n) noexcept {
  std::size_t w = 0;
  const core::Status s =
      core::protocol::encode_names(names, n, stats_buf_.data(), stats_buf_.size(), w);
  if (s != core::Status::kOk) {
    return s;
  }
  return send(stats_buf_.data(), w);
}

}  // namespace hal::linux
