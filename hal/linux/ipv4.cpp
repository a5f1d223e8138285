#include "hal/linux/ipv4.hpp"

#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdlib>

namespace hal::linux {

bool parse_ipv4(const std::string& text, std::uint32_t& addr) {
  in_addr a{};
  if (inet_pton(AF_INET, text.c_str(), &a) != 1) {
    return false;
  }
  addr = ntohl(a.s_addr);
  return true;
}

bool parse_ipv4_endpoint(const std::string& text, Ipv4Endpoint& out, std::string& error) {
  const std::size_t colon = text.find(':');
  const std::string host = text.substr(0, colon);
  Ipv4Endpoint e;
  if (!parse_ipv4(host, e.addr)) {
    error = "expected a dotted IPv4 address (a.b.c.d or a.b.c.d:port), found '" + text + "'";
    return false;
  }
  if (colon != std::string::npos) {
    const std::string p = text.substr(colon + 1);
    char* end = nullptr;
    const long v = std::strtol(p.c_str(), &end, 10);
    if (p.empty() || end == nullptr || *end != '\0' || v < 1 || v > 65535) {
      error = "expected a port 1..65535 after ':', found '" + p + "'";
      return false;
    }
    e.port = static_cast<std::uint16_t>(v);
  }
  out = e;
  return true;
}

bool resolve_ipv4(const std::string& host, std::uint32_t& addr, std::string& error) {
  if (parse_ipv4(host, addr)) {
    return true;
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || res == nullptr) {
    error = "cannot resolve host '" + host + "': " + gai_strerror(rc);
    return false;
  }
  addr = ntohl(reinterpret_cast<const sockaddr_in*>(res->ai_addr)->sin_addr.s_addr);
  freeaddrinfo(res);
  return true;
}

bool is_multicast(std::uint32_t addr) noexcept {
  return (addr >> 28U) == 0xEU;
}

std::string to_string(const Ipv4Endpoint& e) {
  std::string s = std::to_string(e.addr >> 24U) + "." + std::to_string((e.addr >> 16U) & 0xFFU) +
                  "." + std::to_string((e.addr >> 8U) & 0xFFU) + "." +
                  std::to_string(e.addr & 0xFFU);
  if (e.port != 0) {
    s += ":" + std::to_string(e.port);
  }
  return s;
}

}  // namespace hal::linux
