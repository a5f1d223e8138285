#include "hal/linux/udp_frame_source.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hal::linux {

UdpFrameSource::~UdpFrameSource() {
  close();
}

core::Status UdpFrameSource::open(const UdpSourceConfig& config, std::string& error) {
  close();
  std::uint32_t bind_addr = 0;
  if (!parse_ipv4(config.bind_address, bind_addr)) {
    error = "udp.bind: expected a dotted IPv4 address, found '" + config.bind_address + "'";
    return core::Status::kInvalidArgument;
  }
  if (config.allow.size() > kMaxAllow) {
    error = "udp.allow: at most " + std::to_string(kMaxAllow) + " entries, found " +
            std::to_string(config.allow.size());
    return core::Status::kInvalidArgument;
  }
  allow_n_ = 0;
  for (const std::string& a : config.allow) {
    std::string why;
    if (!parse_ipv4_endpoint(a, allow_[allow_n_], why)) {
      error = "udp.allow: " + why;
      return core::Status::kInvalidArgument;
    }
    ++allow_n_;
  }
  allow_any_ = config.allow_any;
  std::uint32_t group = 0;
  std::uint32_t iface = 0;
  const bool multicast = !config.multicast_group.empty();
  if (multicast) {
    if (!parse_ipv4(config.multicast_group, group) || !is_multicast(group)) {
      error = "udp.multicast_group: expected an IPv4 multicast address (224.0.0.0/4), found '" +
              config.multicast_group + "'";
      return core::Status::kInvalidArgument;
    }
    if (!parse_ipv4(config.multicast_interface, iface)) {
      error = "udp.multicast_interface: expected a dotted IPv4 address, found '" +
              config.multicast_interface + "'";
      return core::Status::kInvalidArgument;
    }
  }

  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    error = std::string("udp: socket: ") + std::strerror(errno);
    return core::Status::kIoError;
  }
  const int one = 1;
  if (multicast) {
    // Several receivers of one group on one host need to share the port.
    (void)::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  }
  if (config.receive_buffer_bytes > 0) {
    (void)::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &config.receive_buffer_bytes,
                       sizeof config.receive_buffer_bytes);
  }
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(config.port);
  sa.sin_addr.s_addr = htonl(bind_addr);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&sa), sizeof sa) != 0) {
    error = "udp: bind " + config.bind_address + ":" + std::to_string(config.port) + ": " +
            std::strerror(errno);
    close();
    return core::Status::kIoError;
  }
  socklen_t len = sizeof sa;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&sa), &len) == 0) {
    local_port_ = ntohs(sa.sin_port);
  }
  if (multicast) {
    ip_mreq mreq{};
    mreq.imr_multiaddr.s_addr = htonl(group);
    mreq.imr_interface.s_addr = htonl(iface);
    if (::setsockopt(fd_, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
      error = "udp: join multicast group " + config.multicast_group + " on " +
              config.multicast_interface + ": " + std::strerror(errno);
      close();
      return core::Status::kIoError;
    }
  }
  return core::Status::kOk;
}

void UdpFrameSource::close() noexcept {
  stop();
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
}

bool UdpFrameSource::allowed(std::uint32_t addr, std::uint16_t port) const noexcept {
  if (allow_any_) {
    return true;
  }
  for (std::size_t i = 0; i < allow_n_; ++i) {
    if (allow_[i].addr == addr && (allow_[i].port == 0 || allow_[i].port == port)) {
      return true;
    }
  }
  return false;
}

void UdpFrameSource::read_loop() noexcept {
  pollfd p{};
  p.fd = fd_;
  p.events = POLLIN;
  while (!stop_requested()) {
    const int r = ::poll(&p, 1, 50);
    if (r <= 0) {
      continue;  // timeout or EINTR: check stop and wait again
    }
    // Drain everything that is queued before polling again.
    for (;;) {
      sockaddr_in from{};
      socklen_t from_len = sizeof from;
      const ssize_t n = ::recvfrom(fd_, buf_.data(), buf_.size(), MSG_DONTWAIT | MSG_TRUNC,
                                   reinterpret_cast<sockaddr*>(&from), &from_len);
      if (n < 0) {
        break;  // EAGAIN (drained) or a transient error (e.g. ICMP-induced ECONNREFUSED)
      }
      if (!allowed(ntohl(from.sin_addr.s_addr), ntohs(from.sin_port))) {
        count_rejected_sender();
        continue;
      }
      const auto len = static_cast<std::size_t>(n);
      if (len > core::protocol::kMaxMessageBytes) {
        count_malformed();  // larger than any v1 message (MSG_TRUNC gave the real length)
        continue;
      }
      accept(buf_.data(), len);
    }
  }
}

}  // namespace hal::linux
