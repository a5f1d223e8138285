// IPv4 addresses and endpoints for the UDP HAL and its config: numeric parsing for allowlists,
// name resolution (configure phase only) for targets. Callers: UDP source/sink, gaplessd config,
// `gapless send/listen`. Cost: parse is O(length); resolve may block on DNS (never on the loop).
#pragma once

#include <cstdint>
#include <string>

namespace hal::linux {

/// Address and port in host byte order; port 0 = any (allowlists) or ephemeral (bind).
struct Ipv4Endpoint {
  std::uint32_t addr = 0;
  std::uint16_t port = 0;
};

/// Dotted-quad only ("127.0.0.1"). False for anything else.
[[nodiscard]] bool parse_ipv4(const std::string& text, std::uint32_t& addr);
/// "a.b.c.d" (port 0) or "a.b.c.d:port". `error` says why not.
[[nodiscard]] bool parse_ipv4_endpoint(const std::string& text, Ipv4Endpoint& out,
                                       std::string& error);
/// A host name or dotted quad, resolved to its first IPv4 address (configure phase).
[[nodiscard]] bool resolve_ipv4(const std::string& host, std::uint32_t& addr, std::string& error);
[[nodiscard]] bool is_multicast(std::uint32_t addr) noexcept;
[[nodiscard]] std::string to_string(const Ipv4Endpoint& e);

}  // namespace hal::linux
