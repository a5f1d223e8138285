// `gapless listen udp://HOST:PORT -o OUT [--seconds S]`: records the box's output stream (own
// protocol, docs/protocol.md) to a recording file, format by OUT's extension. Marker names come
// from the stream's names messages when one arrives, else from --names, else M1..Mn. Frames are
// placed by frame number between the first and last received; frames never received are all
// missing (counted as lost). States: measured -> measured; predicted, blended, interpolated ->
// filled; missing -> missing. HOST may be a multicast group (joined on --interface).
// Host tool: may allocate; errors are one line.
#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/protocol/wire.hpp"
#include "host_sim/commands.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/recording.hpp"

namespace host_sim {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;
extern "C" void on_interrupt(int /*sig*/) {
  g_interrupted = 1;
}

double mono_s() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

struct ListenOptions {
  std::string from;
  std::string out;
  double seconds = 0.0;
  std::size_t frames = 0;
  std::string names;
  std::string interface_addr = "0.0.0.0";
  double rate_hz = 0.0;
};

int open_socket(const std::string& url, const std::string& iface) {
  if (url.rfind("udp://", 0) != 0) {
    throw Error("listen: expected udp://HOST:PORT, found '" + url + "'");
  }
  const std::string hp = url.substr(6);
  const std::size_t colon = hp.rfind(':');
  if (colon == std::string::npos) {
    throw Error("listen: expected udp://HOST:PORT, found '" + url + "'");
  }
  const std::string host = hp.substr(0, colon);
  const std::string port_s = hp.substr(colon + 1);
  char* end = nullptr;
  const long port = std::strtol(port_s.c_str(), &end, 10);
  if (port_s.empty() || *end != '\0' || port < 1 || port > 65535) {
    throw Error("listen: expected a port 1..65535, found '" + port_s + "'");
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || res == nullptr) {
    throw Error("listen: cannot resolve '" + host + "': " + gai_strerror(rc));
  }
  const in_addr addr = reinterpret_cast<const sockaddr_in*>(res->ai_addr)->sin_addr;
  freeaddrinfo(res);
  const bool multicast = (ntohl(addr.s_addr) >> 28U) == 0xEU;
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    throw Error(std::string("listen: socket: ") + std::strerror(errno));
  }
  const int one = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const int big = 8 << 20;
  (void)::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<std::uint16_t>(port));
  sa.sin_addr.s_addr = multicast ? htonl(INADDR_ANY) : addr.s_addr;  // groups: bind 0.0.0.0
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&sa), sizeof sa) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw Error("listen: bind " + hp + ": " + why);
  }
  if (multicast) {
    ip_mreq mreq{};
    mreq.imr_multiaddr = addr;
    if (inet_pton(AF_INET, iface.c_str(), &mreq.imr_interface) != 1) {
      ::close(fd);
      throw Error("--interface: expected a dotted IPv4 address, found '" + iface + "'");
    }
    if (::setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw Error("listen: join " + host + " on " + iface + ": " + why);
    }
  }
  return fd;
}

SampleState to_sample_state(core::MarkerState s) {
  switch (s) {
    case core::MarkerState::kMissing:
      return SampleState::kMissing;
    case core::MarkerState::kMeasured:
      return SampleState::kMeasured;
    default:
      return SampleState::kFilled;
  }
}

int run_listen(const ListenOptions& o) {
  const int fd = open_socket(o.from, o.interface_addr);
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::map<std::uint64_t, core::MarkerFrame> frames;
  std::vector<std::string> stream_names;
  core::protocol::StatsMessage last_stats;
  std::uint64_t stats_seen = 0;
  std::uint64_t bad = 0;
  std::uint64_t duplicates = 0;
  std::vector<std::uint8_t> buf(core::protocol::kMaxMessageBytes + 1);
  const double t_end = o.seconds > 0.0 ? mono_s() + o.seconds : 0.0;
  while (g_interrupted == 0) {
    if (o.frames > 0 && frames.size() >= o.frames) {
      break;
    }
    const double now = mono_s();
    if (t_end > 0.0 && now >= t_end) {
      break;
    }
    pollfd p{fd, POLLIN, 0};
    const int wait_ms = t_end > 0.0 ? std::max(1, static_cast<int>((t_end - now) * 1000.0)) : 200;
    if (::poll(&p, 1, std::min(wait_ms, 200)) <= 0) {
      continue;
    }
    const ssize_t n = ::recv(fd, buf.data(), buf.size(), 0);
    if (n <= 0) {
      continue;
    }
    const auto len = static_cast<std::size_t>(n);
    core::protocol::Header h;
    if (core::protocol::check_message(buf.data(), len, h) != core::Status::kOk) {
      ++bad;
      continue;
    }
    if (h.type == core::protocol::MessageType::kMarkers) {
      core::MarkerFrame m;
      if (core::protocol::decode_markers(buf.data(), len, m) != core::Status::kOk) {
        ++bad;
        continue;
      }
      duplicates += frames.count(m.frame_number);
      frames[m.frame_number] = m;
    } else if (h.type == core::protocol::MessageType::kNames) {
      core::protocol::MarkerNames names;
      if (core::protocol::decode_names(buf.data(), len, names) == core::Status::kOk) {
        stream_names.clear();
        for (const core::protocol::MarkerName& nm : names) {
          stream_names.emplace_back(nm.text.data());
        }
      }
    } else if (h.type == core::protocol::MessageType::kStats) {
      if (core::protocol::decode_stats(buf.data(), len, last_stats) == core::Status::kOk) {
        ++stats_seen;
      }
    } else {
      ++bad;  // points frames are input, not the box's output
    }
  }
  ::close(fd);
  if (frames.empty()) {
    throw Error("listen: no marker frames received on " + o.from);
  }

  std::size_t markers = 0;
  for (const auto& [num, m] : frames) {
    markers = std::max(markers, m.markers.size());
  }
  const std::uint64_t first = frames.begin()->first;
  const std::uint64_t last = frames.rbegin()->first;
  const auto span = static_cast<std::size_t>(last - first + 1);

  Recording r;
  double rate = o.rate_hz;
  if (!(rate > 0.0) && frames.size() >= 2) {
    // From the capture stamps: (last - first) over the frame-number distance.
    const auto& a = frames.begin()->second;
    const auto& b = frames.rbegin()->second;
    if (b.stamp_us > a.stamp_us) {
      rate = 1e6 * static_cast<double>(last - first) / static_cast<double>(b.stamp_us - a.stamp_us);
      rate = std::round(rate * 1000.0) / 1000.0;
    }
  }
  r.rate_hz = rate > 0.0 ? rate : 200.0;
  r.first_frame = static_cast<std::int64_t>(first);
  r.format = "gapless-stream";
  r.resize(span, markers);
  std::string names_from = "M1..Mn";
  std::vector<std::string> given;
  if (!o.names.empty()) {
    std::stringstream ss(o.names);
    std::string item;
    while (std::getline(ss, item, ',')) {
      given.push_back(item);
    }
  }
  const std::vector<std::string>& src = !stream_names.empty() ? stream_names : given;
  if (!stream_names.empty()) {
    names_from = "the stream's names message";
  } else if (!given.empty()) {
    names_from = "--names";
  }
  for (std::size_t m = 0; m < markers; ++m) {
    r.names[m] = m < src.size() && !src[m].empty() ? src[m] : "M" + std::to_string(m + 1);
  }
  for (const auto& [num, mf] : frames) {
    const auto f = static_cast<std::size_t>(num - first);
    for (std::size_t m = 0; m < mf.markers.size(); ++m) {
      const core::MarkerSample& s = mf.markers[m];
      const SampleState st = to_sample_state(s.state);
      if (st == SampleState::kMissing) {
        continue;
      }
      r.set(f, m, s.pos_mm, st, st == SampleState::kFilled ? 0.0F : s.expected_error_mm);
    }
  }
  io::write_recording(r, o.out);
  std::fprintf(stderr,
               "gapless listen: %zu frames (%zu lost, %llu duplicates, %llu bad datagrams), %zu "
               "markers named from %s, %.3f Hz, %llu stats messages -> %s\n",
               frames.size(), span - frames.size(), static_cast<unsigned long long>(duplicates),
               static_cast<unsigned long long>(bad), markers, names_from.c_str(), r.rate_hz,
               static_cast<unsigned long long>(stats_seen), o.out.c_str());
  if (stats_seen > 0) {
    std::fprintf(stderr,
                 "gapless listen: last stats: frames_in %llu processed %llu missed deadlines %llu "
                 "malformed %llu bad crc %llu\n",
                 static_cast<unsigned long long>(last_stats.frames_in),
                 static_cast<unsigned long long>(last_stats.frames_processed),
                 static_cast<unsigned long long>(last_stats.missed_deadlines),
                 static_cast<unsigned long long>(last_stats.source_malformed),
                 static_cast<unsigned long long>(last_stats.source_bad_checksum));
  }
  return 0;
}

}  // namespace

void add_listen_command(CLI::App& app, int& exit_code) {
  auto* cmd =
      app.add_subcommand("listen", "Record the box's output stream (own protocol) to a file");
  auto o = std::make_shared<ListenOptions>();
  cmd->add_option("FROM", o->from, "udp://HOST:PORT to listen on (HOST may be a multicast group)")
      ->required();
  cmd->add_option("-o,--output", o->out, "Recording to write (.c3d, .trc, .csv)")->required();
  cmd->add_option("--seconds", o->seconds, "Stop after this long (default: until Ctrl-C)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--frames", o->frames, "Stop after this many marker frames");
  cmd->add_option("--names", o->names, "Comma-separated marker names if the stream sends none");
  cmd->add_option("--interface", o->interface_addr, "Local address to join a multicast group on");
  cmd->add_option("--rate", o->rate_hz, "Frame rate to write (default: from the capture stamps)")
      ->check(CLI::PositiveNumber);
  cmd->callback([&exit_code, o] { exit_code = run_listen(*o); });
}

}  // namespace host_sim
