// `gapless send IN --to udp://HOST:PORT | serial:DEVICE[@BAUD] [--rate HZ] [--loop]
// [--faults PROFILE] [--seed S]`: streams a recording in real time as a camera system would: one
// points frame of the own wire protocol (docs/protocol.md) per recording frame, points = the
// frame's visible samples, source id = column index + 1, paced by absolute deadlines
// (clock_nanosleep TIMER_ABSTIME), frame numbers counting up from 1 (also across --loop
// repetitions). With --faults the simulator's fault injection (docs/SIM.md: occlusions, new and
// anonymous ids, ghosts, swaps, extra noise, dropped frames) is applied first, as in `gapless
// sim`: a dropped frame is never sent (a gap in the frame numbers), points are shuffled.
// UDP: one datagram per frame; serial: the message COBS-encoded between 0x00 delimiters.
// Host tool: may allocate; errors are one line.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "core/protocol/cobs.hpp"
#include "core/protocol/wire.hpp"
#include "host_sim/commands.hpp"
#include "host_sim/engine/sim.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/recording.hpp"

namespace host_sim {
namespace {

std::uint64_t mono_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

void sleep_until_ns(std::uint64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000ULL);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000ULL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::uint16_t parse_port(const std::string& s, const std::string& what) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || v < 1 || v > 65535) {
    throw Error(what + ": expected a port 1..65535, found '" + s + "'");
  }
  return static_cast<std::uint16_t>(v);
}

sockaddr_in resolve(const std::string& host_port, const std::string& what) {
  const std::size_t colon = host_port.rfind(':');
  if (colon == std::string::npos) {
    throw Error(what + ": expected HOST:PORT, found '" + host_port + "'");
  }
  const std::string host = host_port.substr(0, colon);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(parse_port(host_port.substr(colon + 1), what));
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || res == nullptr) {
    throw Error(what + ": cannot resolve '" + host + "': " + gai_strerror(rc));
  }
  sa.sin_addr = reinterpret_cast<const sockaddr_in*>(res->ai_addr)->sin_addr;
  freeaddrinfo(res);
  return sa;
}

// The same rates hal/linux/serial_frame_source.cpp accepts (the host tool does not link the
// Linux HAL).
speed_t baud_constant(unsigned long baud) {
  struct Entry {
    unsigned long baud;
    speed_t speed;
  };
  static const Entry kRates[] = {
      {9600, B9600},       {19200, B19200},     {38400, B38400},     {57600, B57600},
      {115200, B115200},   {230400, B230400},   {460800, B460800},   {500000, B500000},
      {576000, B576000},   {921600, B921600},   {1000000, B1000000}, {1152000, B1152000},
      {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000}, {3000000, B3000000},
      {3500000, B3500000}, {4000000, B4000000},
  };
  for (const Entry& e : kRates) {
    if (e.baud == baud) {
      return e.speed;
    }
  }
  std::string list;
  for (const Entry& e : kRates) {
    list += (list.empty() ? "" : ", ") + std::to_string(e.baud);
  }
  throw Error("--to serial: baud " + std::to_string(baud) +
              " is not supported (supported: " + list + ")");
}

class Output {
 public:
  explicit Output(const std::string& to, const std::string& bind) {
    if (to.rfind("udp://", 0) == 0) {
      dest_ = resolve(to.substr(6), "--to");
      fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
      if (fd_ < 0) {
        throw Error(std::string("--to: socket: ") + std::strerror(errno));
      }
      if (!bind.empty()) {
        const sockaddr_in local = resolve(bind, "--bind");
        if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
          throw Error("--bind " + bind + ": " + std::strerror(errno));
        }
      }
      if ((ntohl(dest_.sin_addr.s_addr) >> 28U) == 0xEU) {
        const unsigned char ttl = 1;
        (void)::setsockopt(fd_, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
      }
      udp_ = true;
      return;
    }
    if (to.rfind("serial:", 0) == 0) {
      std::string dev = to.substr(7);
      unsigned long baud = 921600;
      const std::size_t at = dev.rfind('@');
      if (at != std::string::npos) {
        char* end = nullptr;
        baud = std::strtoul(dev.c_str() + at + 1, &end, 10);
        if (*end != '\0' || baud == 0) {
          throw Error("--to serial: expected DEVICE@BAUD, found '" + to + "'");
        }
        dev.resize(at);
      }
      const speed_t speed = baud_constant(baud);
      fd_ = ::open(dev.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
      if (fd_ < 0) {
        throw Error("--to serial: cannot open '" + dev + "': " + std::strerror(errno));
      }
      termios t{};
      if (::tcgetattr(fd_, &t) == 0) {
        ::cfmakeraw(&t);
        t.c_cflag |= CLOCAL | CREAD;
        ::cfsetispeed(&t, speed);
        ::cfsetospeed(&t, speed);
        if (::tcsetattr(fd_, TCSANOW, &t) != 0) {
          throw Error("--to serial: cannot configure '" + dev + "': " + std::strerror(errno));
        }
      }
      return;
    }
    throw Error("--to: expected udp://HOST:PORT or serial:DEVICE[@BAUD], found '" + to + "'");
  }
  ~Output() {
    if (fd_ >= 0) {
      ::close(fd_);
    }
  }
  Output(const Output&) = delete;
  Output& operator=(const Output&) = delete;

  /// False when the OS refused (counted by the caller; a stream goes on).
  bool send(const std::uint8_t* msg, std::size_t n) {
    if (udp_) {
      return ::sendto(fd_, msg, n, 0, reinterpret_cast<const sockaddr*>(&dest_), sizeof dest_) ==
             static_cast<ssize_t>(n);
    }
    // A leading delimiter ends any torn frame the receiver may hold; then COBS, then 0x00.
    serial_buf_.resize(core::protocol::cobs_max_encoded_bytes(n) + 2);
    std::size_t w = 0;
    if (core::protocol::cobs_encode(msg, n, serial_buf_.data() + 1, serial_buf_.size() - 2, w) !=
        core::Status::kOk) {
      return false;
    }
    serial_buf_[0] = 0;
    serial_buf_[w + 1] = 0;
    std::size_t off = 0;
    const std::size_t total = w + 2;
    while (off < total) {
      const ssize_t k = ::write(fd_, serial_buf_.data() + off, total - off);
      if (k < 0 && errno == EINTR) {
        continue;
      }
      if (k <= 0) {
        return false;
      }
      off += static_cast<std::size_t>(k);
    }
    return true;
  }

 private:
  int fd_ = -1;
  bool udp_ = false;
  sockaddr_in dest_{};
  std::vector<std::uint8_t> serial_buf_;
};

struct SendOptions {
  std::string in;
  std::string to;
  std::string bind;
  double rate_hz = 0.0;
  bool loop = false;
  std::size_t frames = 0;
  std::string faults;  // fault profile (TOML); empty = the recording as it is
  std::uint64_t seed = 1;
};

/// The frames to stream: the recording's visible samples (source id = column + 1, residuals
/// kept), or, with a fault profile, the simulator's injected input.
engine::SimInput frames_to_send(const Recording& r, const SendOptions& o) {
  if (!o.faults.empty()) {
    const engine::FaultProfile profile = engine::read_fault_profile(o.faults);
    std::vector<int> columns(r.marker_count());
    for (std::size_t c = 0; c < columns.size(); ++c) {
      columns[c] = static_cast<int>(c);
    }
    return engine::inject_faults(r, columns, profile, o.seed);
  }
  engine::SimInput in;
  in.frames.resize(r.frame_count());
  for (std::size_t f = 0; f < r.frame_count(); ++f) {
    engine::SimFrame& sf = in.frames[f];
    for (std::size_t m = 0; m < r.marker_count(); ++m) {
      if (!r.has(f, m)) {
        continue;
      }
      core::Point p;
      p.pos_mm = r.pos(f, m);
      p.source_id = static_cast<std::uint32_t>(m + 1);
      const float res = r.residual_mm.empty() ? -1.0F : r.residual_mm[r.index(f, m)];
      p.residual_mm = res >= 0.0F ? res : -1.0F;
      sf.points.push_back(p);
    }
  }
  return in;
}

int run_send(const SendOptions& o) {
  const Recording r = io::read_recording(o.in);
  const double rate = o.rate_hz > 0.0 ? o.rate_hz : r.rate_hz;
  if (!(rate > 0.0)) {
    throw Error(o.in + ": the recording has no frame rate; give --rate HZ");
  }
  if (r.frame_count() == 0) {
    throw Error(o.in + ": no frames to send");
  }
  Output out(o.to, o.bind);
  const auto period_ns = static_cast<std::uint64_t>(std::llround(1e9 / rate));
  std::vector<std::uint8_t> buf(core::protocol::kMaxMessageBytes);
  core::PointFrame pf;
  std::uint64_t sent = 0;
  std::uint64_t failures = 0;
  std::uint64_t truncated_frames = 0;
  std::uint64_t dropped = 0;
  std::uint64_t late_max_ns = 0;
  const engine::SimInput input = frames_to_send(r, o);
  const std::uint64_t start_ns = mono_ns() + 1'000'000;  // first frame 1 ms from now
  for (std::uint64_t k = 0;; ++k) {
    if (o.frames > 0 && k >= o.frames) {
      break;
    }
    const std::size_t f = static_cast<std::size_t>(k % r.frame_count());
    if (!o.loop && k >= r.frame_count()) {
      break;
    }
    const engine::SimFrame& sf = input.frames[f];
    if (sf.dropped) {
      ++dropped;  // never delivered: the receiver sees a gap in the frame numbers
      continue;
    }
    pf.frame_number = k + 1;
    pf.stamp_us = (k * period_ns) / 1000U;
    pf.points.clear();
    bool truncated = false;
    for (const core::Point& p : sf.points) {
      if (pf.points.push_back(p) != core::Status::kOk) {
        truncated = true;  // more than kMaxPoints visible
      }
    }
    truncated_frames += truncated ? 1U : 0U;
    std::size_t n = 0;
    if (core::protocol::encode_points(pf, buf.data(), buf.size(), n) != core::Status::kOk) {
      throw Error("internal: a points frame did not encode");
    }
    const std::uint64_t deadline = start_ns + k * period_ns;
    sleep_until_ns(deadline);
    late_max_ns = std::max(late_max_ns, mono_ns() - deadline);
    if (out.send(buf.data(), n)) {
      ++sent;
    } else {
      ++failures;
    }
  }
  std::fprintf(stderr,
               "gapless send: %llu frames of %zu markers to %s at %.3f Hz (send failures %llu, "
               "frames with more than %zu points truncated %llu, latest send %.2f ms late)\n",
               static_cast<unsigned long long>(sent), r.marker_count(), o.to.c_str(), rate,
               static_cast<unsigned long long>(failures), core::kMaxPoints,
               static_cast<unsigned long long>(truncated_frames),
               static_cast<double>(late_max_ns) / 1e6);
  if (!o.faults.empty()) {
    std::fprintf(stderr,
                 "gapless send: faults from %s, seed %llu: %llu frames dropped (not sent), %zu "
                 "occlusions, %zu ghost points, %zu swaps, %zu anonymous segments (per pass)\n",
                 o.faults.c_str(), static_cast<unsigned long long>(o.seed),
                 static_cast<unsigned long long>(dropped), input.occlusions, input.ghost_points,
                 input.swaps_injected, input.anonymous_segments);
  }
  return failures == 0 ? 0 : 1;
}

}  // namespace

void add_send_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "send", "Stream a recording as points frames (own protocol) in real time, like a camera");
  auto o = std::make_shared<SendOptions>();
  cmd->add_option("IN", o->in, "Recording (.c3d, .trc, Vicon .csv, Qualisys .tsv, .csv)")
      ->required();
  cmd->add_option("--to", o->to, "udp://HOST:PORT or serial:DEVICE[@BAUD] (default 921600)")
      ->required();
  cmd->add_option("--bind", o->bind, "UDP: local ADDR:PORT to send from (for allowlists)");
  cmd->add_option("--rate", o->rate_hz, "Frame rate in Hz (default: the recording's)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--loop", o->loop, "Start again at the end (frame numbers keep counting)");
  cmd->add_option("--frames", o->frames, "Stop after this many frames (0 = the recording once)");
  cmd->add_option("--faults", o->faults,
                  "Inject the simulator's faults first (fault profile TOML, docs/SIM.md)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--seed", o->seed, "Random seed of the fault injection");
  cmd->callback([&exit_code, o] { exit_code = run_send(*o); });
}

}  // namespace host_sim
