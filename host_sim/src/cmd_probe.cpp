// `gapless probe-latency --to udp://HOST:PORT --from udp://HOST:PORT [--markers N] ...`: the
// end-to-end latency of a box, datagram in to datagram out. Sends the frames of a synthetic
// scene (host_sim::SyntheticScene: rigid bodies of four markers, smooth motion, optional
// occlusions and ghosts) as points frames of the own protocol (docs/protocol.md) and matches
// each marker frame that comes back by its frame number. Latency = kernel receive time of the
// output datagram (SO_TIMESTAMPNS) minus the time just before the input's sendto (both
// CLOCK_REALTIME); the user-space figure (recv return minus sendto, CLOCK_MONOTONIC) is
// reported too. The send period is --drift-ppm longer than 1/rate: the camera's clock is not
// locked to the box's, and the drift sweeps the arrival phase over the box's whole loop
// period (1000 ppm: once per 1000 frames), so the percentiles cover every phase instead of
// one arbitrary one. The first --warmup frames are sent but not scored (start-up
// identification). `--write-scene FILE` writes the scene as a labeled recording instead (to
// learn a model with `gapless model`). Host tool: may allocate; errors are one line.
#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/protocol/wire.hpp"
#include "host_sim/commands.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/synthetic_scene.hpp"

namespace host_sim {
namespace {

std::int64_t clock_ns(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

void sleep_until_mono_ns(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000LL);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

sockaddr_in resolve_udp(const std::string& url, const std::string& what, bool url_form) {
  std::string hp = url;
  if (url_form) {
    if (url.rfind("udp://", 0) != 0) {
      throw Error(what + ": expected udp://HOST:PORT, found '" + url + "'");
    }
    hp = url.substr(6);
  }
  const std::size_t colon = hp.rfind(':');
  if (colon == std::string::npos) {
    throw Error(what + ": expected HOST:PORT, found '" + url + "'");
  }
  const std::string port_s = hp.substr(colon + 1);
  char* end = nullptr;
  const long port = std::strtol(port_s.c_str(), &end, 10);
  if (port_s.empty() || *end != '\0' || port < 0 || port > 65535) {
    throw Error(what + ": expected a port 0..65535, found '" + port_s + "'");
  }
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  const std::string host = hp.substr(0, colon);
  const int rc = getaddrinfo(host.c_str(), nullptr, &hints, &res);
  if (rc != 0 || res == nullptr) {
    throw Error(what + ": cannot resolve '" + host + "': " + gai_strerror(rc));
  }
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<std::uint16_t>(port));
  sa.sin_addr = reinterpret_cast<const sockaddr_in*>(res->ai_addr)->sin_addr;
  freeaddrinfo(res);
  return sa;
}

class Socket {
 public:
  Socket() : fd_(::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0)) {
    if (fd_ < 0) {
      throw Error(std::string("probe-latency: socket: ") + std::strerror(errno));
    }
  }
  ~Socket() { ::close(fd_); }
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;
  [[nodiscard]] int fd() const noexcept { return fd_; }
  void bind_to(const sockaddr_in& sa, const std::string& what) const {
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&sa), sizeof sa) != 0) {
      throw Error(what + ": bind: " + std::strerror(errno));
    }
  }

 private:
  int fd_;
};

struct ProbeOptions {
  std::string to;
  std::string from;
  std::string bind;
  std::size_t markers = 64;
  std::size_t ghosts = 0;
  double occlusion = 0.0;
  double rate_hz = 200.0;
  double drift_ppm = 1000.0;
  double seconds = 10.0;
  std::size_t warmup = 200;
  double linger_s = 0.5;
  std::uint64_t seed = 1;
  std::string write_scene;
  std::size_t scene_frames = 4000;
  std::string json;
};

struct Summary {
  double p50 = 0.0;
  double p99 = 0.0;
  double max = 0.0;
  double min = 0.0;
  double mean = 0.0;
};

Summary summarize(std::vector<double> v) {
  Summary s;
  if (v.empty()) {
    return s;
  }
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {
    const auto i = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
    return v[std::min(i, v.size() - 1)];
  };
  s.p50 = at(0.50);
  s.p99 = at(0.99);
  s.max = v.back();
  s.min = v.front();
  double sum = 0.0;
  for (double x : v) {
    sum += x;
  }
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

int write_scene(const ProbeOptions& o, const SceneOptions& so) {
  const SyntheticScene scene(so);
  io::write_recording(scene.recording(o.scene_frames), o.write_scene);
  std::fprintf(stderr, "gapless probe-latency: %zu frames of %zu markers -> %s\n", o.scene_frames,
               o.markers, o.write_scene.c_str());
  return 0;
}

int run_probe(const ProbeOptions& o) {
  SceneOptions so;
  so.markers = o.markers;
  so.ghosts = o.ghosts;
  so.rate_hz = o.rate_hz;
  so.occlusion_probability = o.occlusion;
  so.seed = o.seed;
  if (!o.write_scene.empty()) {
    return write_scene(o, so);
  }
  if (o.to.empty() || o.from.empty()) {
    throw Error("probe-latency: --to and --from are required (or --write-scene FILE)");
  }
  const SyntheticScene scene(so);
  const auto n_frames = static_cast<std::size_t>(std::llround(o.seconds * o.rate_hz));
  if (n_frames <= o.warmup) {
    throw Error("probe-latency: --seconds: " + std::to_string(n_frames) +
                " frames do not exceed --warmup " + std::to_string(o.warmup));
  }
  // Every datagram is encoded before the run, so building frames never delays a send.
  std::vector<std::vector<std::uint8_t>> msgs(n_frames);
  {
    auto pf = std::make_unique<core::PointFrame>();
    for (std::size_t f = 0; f < n_frames; ++f) {
      scene.frame(f, *pf);
      msgs[f].resize(core::protocol::kMaxMessageBytes);
      std::size_t n = 0;
      if (core::protocol::encode_points(*pf, msgs[f].data(), msgs[f].size(), n) !=
          core::Status::kOk) {
        throw Error("internal: a points frame did not encode");
      }
      msgs[f].resize(n);
    }
  }

  Socket tx;
  Socket rx;
  const sockaddr_in dest = resolve_udp(o.to, "--to", true);
  if (!o.bind.empty()) {
    tx.bind_to(resolve_udp(o.bind, "--bind", false), "--bind " + o.bind);
  }
  const int one = 1;
  (void)::setsockopt(rx.fd(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const int big = 8 << 20;
  (void)::setsockopt(rx.fd(), SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  const bool kernel_stamps =
      ::setsockopt(rx.fd(), SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) == 0;
  timeval tv{0, 100'000};
  (void)::setsockopt(rx.fd(), SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  rx.bind_to(resolve_udp(o.from, "--from", true), "--from " + o.from);

  // Send times by frame number (1-based); written before sendto, read after the matching
  // output arrived (the round trip through the kernel orders them; atomics make it formal).
  std::vector<std::atomic<std::int64_t>> sent_real(n_frames + 1);
  std::vector<std::atomic<std::int64_t>> sent_mono(n_frames + 1);
  for (std::size_t i = 0; i <= n_frames; ++i) {
    sent_real[i].store(0);
    sent_mono[i].store(0);
  }
  std::vector<double> lat_kernel_us;
  std::vector<double> lat_user_us;
  std::vector<char> seen(n_frames + 1, 0);
  std::uint64_t received = 0;
  std::uint64_t duplicates = 0;
  std::uint64_t unmatched = 0;
  std::uint64_t bad = 0;
  std::uint64_t stats_messages = 0;
  std::uint64_t names_messages = 0;
  core::protocol::StatsMessage last_stats;
  std::atomic<bool> stop{false};

  std::thread receiver([&] {
    std::vector<std::uint8_t> buf(core::protocol::kMaxMessageBytes + 1);
    alignas(cmsghdr) char control[256];
    while (!stop.load()) {
      iovec iov{buf.data(), buf.size()};
      msghdr mh{};
      mh.msg_iov = &iov;
      mh.msg_iovlen = 1;
      mh.msg_control = control;
      mh.msg_controllen = sizeof control;
      const ssize_t n = ::recvmsg(rx.fd(), &mh, 0);
      const std::int64_t user_mono = clock_ns(CLOCK_MONOTONIC);
      if (n <= 0) {
        continue;
      }
      std::int64_t kernel_real = 0;
      for (cmsghdr* c = CMSG_FIRSTHDR(&mh); c != nullptr; c = CMSG_NXTHDR(&mh, c)) {
        if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          kernel_real = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
        }
      }
      const auto len = static_cast<std::size_t>(n);
      core::protocol::Header h;
      if (core::protocol::check_message(buf.data(), len, h) != core::Status::kOk) {
        ++bad;
        continue;
      }
      if (h.type == core::protocol::MessageType::kStats) {
        stats_messages +=
            core::protocol::decode_stats(buf.data(), len, last_stats) == core::Status::kOk ? 1U
                                                                                           : 0U;
        continue;
      }
      if (h.type == core::protocol::MessageType::kNames) {
        ++names_messages;
        continue;
      }
      if (h.type != core::protocol::MessageType::kMarkers) {
        ++bad;
        continue;
      }
      ++received;
      if (h.frame_number == 0 || h.frame_number > n_frames) {
        ++unmatched;
        continue;
      }
      const auto k = static_cast<std::size_t>(h.frame_number);
      const std::int64_t t_real = sent_real[k].load(std::memory_order_acquire);
      const std::int64_t t_mono = sent_mono[k].load(std::memory_order_acquire);
      if (t_mono == 0) {
        ++unmatched;  // not sent by this run
        continue;
      }
      if (seen[k] != 0) {
        ++duplicates;
        continue;
      }
      seen[k] = 1;
      if (k <= o.warmup) {
        continue;
      }
      lat_user_us.push_back(static_cast<double>(user_mono - t_mono) * 1e-3);
      if (kernel_real != 0) {
        lat_kernel_us.push_back(static_cast<double>(kernel_real - t_real) * 1e-3);
      }
    }
  });

  const double period_ns = 1e9 / o.rate_hz * (1.0 + o.drift_ppm * 1e-6);
  const std::int64_t start_ns = clock_ns(CLOCK_MONOTONIC) + 20'000'000;
  std::uint64_t send_failures = 0;
  for (std::size_t f = 0; f < n_frames; ++f) {
    sleep_until_mono_ns(start_ns + std::llround(static_cast<double>(f) * period_ns));
    sent_real[f + 1].store(clock_ns(CLOCK_REALTIME), std::memory_order_release);
    sent_mono[f + 1].store(clock_ns(CLOCK_MONOTONIC), std::memory_order_release);
    const std::vector<std::uint8_t>& m = msgs[f];
    if (::sendto(tx.fd(), m.data(), m.size(), 0, reinterpret_cast<const sockaddr*>(&dest),
                 sizeof dest) != static_cast<ssize_t>(m.size())) {
      ++send_failures;
    }
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(o.linger_s));
  stop.store(true);
  receiver.join();

  std::size_t matched = 0;
  for (std::size_t k = 1; k <= n_frames; ++k) {
    matched += seen[k] != 0 ? 1U : 0U;
  }
  const Summary ks = summarize(lat_kernel_us);
  const Summary us = summarize(lat_user_us);
  const std::size_t scored = lat_user_us.size();
  const std::size_t expected = n_frames - o.warmup;
  char line[1024];
  std::snprintf(
      line, sizeof line,
      "sent=%zu send_failures=%llu received=%llu matched=%zu lost=%zu duplicates=%llu "
      "unmatched=%llu bad=%llu scored=%zu stats_messages=%llu names_messages=%llu markers=%zu "
      "ghosts=%zu rate_hz=%.3f drift_ppm=%.0f kernel_stamps=%s\n"
      "latency_us p50=%.1f p99=%.1f max=%.1f min=%.1f mean=%.1f (kernel rx stamp - before "
      "sendto)\n"
      "user_latency_us p50=%.1f p99=%.1f max=%.1f min=%.1f mean=%.1f (recv return - before "
      "sendto)\n",
      n_frames, static_cast<unsigned long long>(send_failures),
      static_cast<unsigned long long>(received), matched, n_frames - matched,
      static_cast<unsigned long long>(duplicates), static_cast<unsigned long long>(unmatched),
      static_cast<unsigned long long>(bad), scored, static_cast<unsigned long long>(stats_messages),
      static_cast<unsigned long long>(names_messages), o.markers, o.ghosts, o.rate_hz, o.drift_ppm,
      kernel_stamps && !lat_kernel_us.empty() ? "yes" : "no", ks.p50, ks.p99, ks.max, ks.min,
      ks.mean, us.p50, us.p99, us.max, us.min, us.mean);
  std::fputs(line, stdout);
  if (stats_messages > 0) {
    std::printf(
        "box_stats frames_in=%llu processed=%llu dropped_backlog=%llu missed_deadlines=%llu "
        "overruns=%llu wake_late_p99_le_us=%llu wake_late_max_us=%llu process_p99_le_us=%llu "
        "process_max_us=%llu\n",
        static_cast<unsigned long long>(last_stats.frames_in),
        static_cast<unsigned long long>(last_stats.frames_processed),
        static_cast<unsigned long long>(last_stats.frames_dropped_backlog),
        static_cast<unsigned long long>(last_stats.missed_deadlines),
        static_cast<unsigned long long>(last_stats.overruns),
        static_cast<unsigned long long>(last_stats.wake_late_p99_us),
        static_cast<unsigned long long>(last_stats.wake_late_max_us),
        static_cast<unsigned long long>(last_stats.process_p99_us),
        static_cast<unsigned long long>(last_stats.process_max_us));
  }
  if (!o.json.empty()) {
    std::ofstream js(o.json);
    if (!js) {
      throw Error("--json " + o.json + ": cannot write");
    }
    const auto num = [](double v) { return std::isfinite(v) ? v : 0.0; };
    js << "{\"sent\": " << n_frames << ", \"send_failures\": " << send_failures
       << ", \"received\": " << received << ", \"matched\": " << matched
       << ", \"lost\": " << (n_frames - matched) << ", \"duplicates\": " << duplicates
       << ", \"scored\": " << scored << ", \"expected_scored\": " << expected
       << ", \"warmup\": " << o.warmup << ", \"markers\": " << o.markers
       << ", \"ghosts\": " << o.ghosts << ", \"rate_hz\": " << o.rate_hz
       << ", \"drift_ppm\": " << o.drift_ppm << ", \"stats_messages\": " << stats_messages
       << ", \"kernel_stamps\": " << (lat_kernel_us.empty() ? "false" : "true")
       << ", \"latency_us\": {\"p50\": " << num(ks.p50) << ", \"p99\": " << num(ks.p99)
       << ", \"max\": " << num(ks.max) << ", \"min\": " << num(ks.min)
       << ", \"mean\": " << num(ks.mean) << "}, \"user_latency_us\": {\"p50\": " << num(us.p50)
       << ", \"p99\": " << num(us.p99) << ", \"max\": " << num(us.max)
       << ", \"min\": " << num(us.min) << ", \"mean\": " << num(us.mean) << "}}\n";
  }
  if (matched == 0) {
    std::fprintf(stderr, "gapless probe-latency: no marker frame came back on %s\n",
                 o.from.c_str());
    return 1;
  }
  return send_failures == 0 ? 0 : 1;
}

}  // namespace

void add_probe_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "probe-latency", "Measure a box's end-to-end latency (points datagram in, marker frame out)");
  auto o = std::make_shared<ProbeOptions>();
  cmd->add_option("--to", o->to, "udp://HOST:PORT of the box's input");
  cmd->add_option("--from", o->from, "udp://HOST:PORT to receive the box's output on");
  cmd->add_option("--bind", o->bind, "Local ADDR:PORT to send from (for allowlists)");
  cmd->add_option("--markers", o->markers, "Markers in the synthetic scene (default 64)")
      ->check(CLI::Range(1, 128));
  cmd->add_option("--ghosts", o->ghosts, "Ghost points per frame (default 0)");
  cmd->add_option("--occlusion", o->occlusion,
                  "Probability of a hidden run per marker and 2 s window (default 0)")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--rate", o->rate_hz, "Frame rate in Hz (default 200)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--drift-ppm", o->drift_ppm,
                  "Send period longer than 1/rate by this much (default 1000: the arrival "
                  "phase sweeps the box's loop period once per 1000 frames)")
      ->check(CLI::Range(0.0, 100000.0));
  cmd->add_option("--seconds", o->seconds, "Length of the run (default 10)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--warmup", o->warmup, "Frames sent first and not scored (default 200)");
  cmd->add_option("--linger", o->linger_s, "Seconds to wait for late output (default 0.5)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", o->seed, "Scene seed (default 1)");
  cmd->add_option("--json", o->json, "Also write the results as JSON to this file");
  cmd->add_option("--write-scene", o->write_scene,
                  "Write the scene as a labeled recording (.c3d, .trc, .csv) and exit");
  cmd->add_option("--scene-frames", o->scene_frames, "Frames for --write-scene (default 4000)");
  cmd->callback([&exit_code, o] { exit_code = run_probe(*o); });
}

}  // namespace host_sim
