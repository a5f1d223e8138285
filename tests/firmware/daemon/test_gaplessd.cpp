// The real gaplessd binary (GAPLESSD_BIN, emulator-prefixed in cross builds): --check-config on
// the example config and on a bad one, then a run on loopback: points frames in over UDP, marker
// frames, names and stats messages out, READY/STATUS/WATCHDOG to NOTIFY_SOCKET, clean SIGTERM.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "core/protocol/wire.hpp"
#include "process_helpers.hpp"

extern char** environ;

namespace {

std::string bin() {
  const char* b = std::getenv("GAPLESSD_BIN");
  REQUIRE(b != nullptr);
  return b;
}
std::string source_dir() {
  const char* s = std::getenv("GAPLESS_SOURCE_DIR");
  REQUIRE(s != nullptr);
  return s;
}

struct Run {
  int code = -1;
  std::string out;
};
Run run(const std::string& args) {
  Run r;
  FILE* p = popen((bin() + " " + args + " 2>&1").c_str(), "r");
  REQUIRE(p != nullptr);
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p) != nullptr) {
    r.out += buf.data();
  }
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string temp_dir() {
  char tmpl[] = "/tmp/gaplessd-test-XXXXXX";
  const char* d = mkdtemp(tmpl);
  REQUIRE(d != nullptr);
  return d;
}

struct Udp {
  int fd = -1;
  std::uint16_t port = 0;
  Udp() {
    fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in sa{};
    sa.sin_family = AF_INET;
    inet_pton(AF_INET, "127.0.0.1", &sa.sin_addr);
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0);
    socklen_t len = sizeof sa;
    getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len);
    port = ntohs(sa.sin_port);
  }
  ~Udp() { ::close(fd); }
  void send_to(const std::vector<std::uint8_t>& b, std::uint16_t to_port) const {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(to_port);
    inet_pton(AF_INET, "127.0.0.1", &to.sin_addr);
    (void)::sendto(fd, b.data(), b.size(), 0, reinterpret_cast<sockaddr*>(&to), sizeof to);
  }
  std::vector<std::uint8_t> recv(int timeout_ms) const {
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

}  // namespace

using test_support::free_port;

TEST_CASE("gaplessd --check-config accepts the example config") {
  const Run r = run("--config " + source_dir() + "/firmware/gaplessd.example.toml --check-config");
  INFO(r.out);
  CHECK(r.code == 0);
  CHECK(r.out.find(": ok") != std::string::npos);
}

TEST_CASE("gaplessd --check-config rejects a bad config naming each field, exit 1") {
  const std::string dir = temp_dir();
  const std::string path = dir + "/gaplessd.toml";
  std::ofstream(path) << "rate_hz = 200\nlag_frames = 99\n[input.udp]\nport = 70000\n"
                         "allow = [\"127.0.0.1\"]\n[output.udp]\nhost = \"127.0.0.1\"\nport = 1\n"
                         "[realtime]\npriority = 1\nturbo = true\n";
  const Run r = run("--config " + path + " --check-config");
  INFO(r.out);
  CHECK(r.code == 1);
  CHECK(r.out.find(path + ": input.udp.port: expected 1..65535, found 70000") != std::string::npos);
  CHECK(r.out.find(path + ": lag_frames: expected 0..50, found 99") != std::string::npos);
  CHECK(r.out.find(path + ": realtime.turbo: unknown key") != std::string::npos);
  std::remove(path.c_str());
  ::rmdir(dir.c_str());
  const Run missing = run("--config /no/such.toml --check-config");
  CHECK(missing.code == 1);
  const Run none = run("");
  CHECK(none.code == 2);
}

TEST_CASE("gaplessd reads the model named in the config at start; a bad one names file and line") {
  const std::string dir = temp_dir();
  const std::string cfg = dir + "/gaplessd.toml";
  const std::string model = dir + "/model.toml";
  std::ofstream(cfg) << "rate_hz = 200\nlag_frames = 3\nmodel = \"" << model << "\"\n"
                     << "[input.udp]\nbind = \"127.0.0.1\"\nport = " << free_port()
                     << "\nallow = [\"127.0.0.1\"]\n[output.udp]\nhost = \"127.0.0.1\"\nport = "
                     << free_port() << "\n[realtime]\nmlock = false\n";
  const std::string good =
      "format = \"gapless-model\"\nversion = 1\nnoise_mm = 0.5\nmarkers = [\"A\", \"B\", "
      "\"C\"]\n\n[[constraint]]\na = \"A\"\nb = \"B\"\nmean_mm = 100.0\nstd_mm = 1.0\n";
  std::ofstream(model) << good;
  const Run ok = run("--config " + cfg + " --check-config");
  INFO(ok.out);
  CHECK(ok.code == 0);

  // Line 3: noise_mm is not a number.
  std::ofstream(model) << "format = \"gapless-model\"\nversion = 1\nnoise_mm = \"small\"\n"
                       << "markers = [\"A\", \"B\"]\n";
  const Run bad = run("--config " + cfg + " --check-config");
  INFO(bad.out);
  CHECK(bad.code == 1);
  CHECK(bad.out.find(cfg + ": model: " + model + ":3: field 'noise_mm' must be a number") !=
        std::string::npos);
  // The daemon itself refuses to start with it (before any socket is opened).
  const Run start = run("--config " + cfg);
  INFO(start.out);
  CHECK(start.code == 1);
  CHECK(start.out.find(model + ":3:") != std::string::npos);

  // A constraint naming an unknown marker: the line of the field.
  std::ofstream(model) << "format = \"gapless-model\"\nversion = 1\nnoise_mm = 0.5\n"
                       << "markers = [\"A\", \"B\"]\n[[constraint]]\na = \"A\"\nb = \"Z\"\n"
                       << "mean_mm = 10.0\nstd_mm = 1.0\n";
  const Run unknown = run("--config " + cfg + " --check-config");
  INFO(unknown.out);
  CHECK(unknown.code == 1);
  CHECK(unknown.out.find(model + ":7: field 'b': unknown marker 'Z'") != std::string::npos);
  std::remove(model.c_str());
  std::remove(cfg.c_str());
  ::rmdir(dir.c_str());
}

TEST_CASE("gaplessd runs on loopback: frames in, markers, names and stats out, clean SIGTERM") {
  const std::string dir = temp_dir();
  const std::string cfg_path = dir + "/gaplessd.toml";
  const std::string log_path = dir + "/log.txt";
  const std::string notify_path = dir + "/notify";
  Udp tx;
  Udp rx;
  const std::uint16_t in_port = free_port();
  {
    std::ofstream f(cfg_path);
    f << "rate_hz = 200\nstats_interval_s = 0.2\nmarkers = 2\nnames = [\"LASI\", \"RASI\"]\n"
      << "input_timeout_ms = 2000\n"
      << "[input.udp]\nbind = \"127.0.0.1\"\nport = " << in_port
      << "\nallow = [\"127.0.0.1:" << tx.port << "\"]\n"
      << "[output.udp]\nhost = \"127.0.0.1\"\nport = " << rx.port << "\n"
      << "[realtime]\nmlock = true\npriority = 10\ncpu = 0\n";
  }
  // Our own NOTIFY_SOCKET, as systemd would provide.
  const int nfd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  REQUIRE(nfd >= 0);
  sockaddr_un sa{};
  sa.sun_family = AF_UNIX;
  std::snprintf(sa.sun_path, sizeof sa.sun_path, "%s", notify_path.c_str());
  REQUIRE(::bind(nfd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0);
  setenv("NOTIFY_SOCKET", notify_path.c_str(), 1);
  setenv("WATCHDOG_USEC", "200000", 1);
  unsetenv("WATCHDOG_PID");

  const std::string cmd = "exec " + bin() + " --config " + cfg_path + " 2>" + log_path;
  const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
  pid_t pid = 0;
  REQUIRE(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char* const*>(argv), environ) ==
          0);
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  // A failed REQUIRE must not leave the daemon running.
  struct Reaper {
    pid_t pid;
    bool reaped = false;
    ~Reaper() {
      if (!reaped) {
        ::kill(pid, SIGKILL);
        (void)::waitpid(pid, nullptr, 0);
      }
    }
  } reaper{pid};

  // READY=1 tells us the daemon is set up and its socket is bound.
  std::vector<std::string> notes;
  // The daemon drops notifications (never blocks) once the socket holds
  // net.unix.max_dgram_qlen (10) unread datagrams, as with a stalled systemd; it sends about 15
  // a second, so the test reads them all the time, not only at the end, to see them all.
  const auto drain_notes = [&] {
    for (;;) {
      char buf[256];
      const ssize_t n = ::recv(nfd, buf, sizeof buf, MSG_DONTWAIT);
      if (n <= 0) {
        break;
      }
      notes.emplace_back(buf, static_cast<std::size_t>(n));
    }
  };
  bool ready = false;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!ready && std::chrono::steady_clock::now() < give_up) {
    pollfd p{nfd, POLLIN, 0};
    if (::poll(&p, 1, 100) > 0) {
      char buf[256];
      const ssize_t n = ::recv(nfd, buf, sizeof buf, 0);
      if (n > 0) {
        notes.emplace_back(buf, static_cast<std::size_t>(n));
        ready = ready || notes.back() == "READY=1";
      }
    }
  }
  REQUIRE(ready);

  // 100 frames at 200 Hz, two points each (source ids 1, 2).
  for (std::uint64_t n = 1; n <= 100; ++n) {
    core::PointFrame f;
    f.frame_number = n;
    f.stamp_us = n * 5000U;
    for (std::uint32_t id = 1; id <= 2; ++id) {
      core::Point p;
      p.pos_mm = core::Vec3f(static_cast<float>(n), static_cast<float>(id), 1.5F);
      p.source_id = id;
      (void)f.points.push_back(p);
    }
    std::vector<std::uint8_t> b(core::protocol::kMaxMessageBytes);
    std::size_t len = 0;
    REQUIRE(core::protocol::encode_points(f, b.data(), b.size(), len) == core::Status::kOk);
    b.resize(len);
    tx.send_to(b, in_port);
    drain_notes();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::vector<core::MarkerFrame> frames;
  bool got_names = false;
  bool got_stats = false;
  core::protocol::StatsMessage stats;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  // A stall of the (shared) machine may make the loop drop a backlog of input frames to stay
  // on time (its policy, counted in frames_dropped_backlog): every frame is processed or
  // counted as dropped.
  const auto accounted = [&] {
    return stats.frames_processed + stats.frames_dropped_backlog >= 100 &&
           frames.size() >= stats.frames_processed;
  };
  while ((!got_names || !got_stats || !accounted()) && std::chrono::steady_clock::now() < until) {
    drain_notes();
    const auto b = rx.recv(200);
    core::protocol::Header h;
    if (b.empty() || core::protocol::check_message(b.data(), b.size(), h) != core::Status::kOk) {
      continue;
    }
    if (h.type == core::protocol::MessageType::kMarkers) {
      core::MarkerFrame m;
      REQUIRE(core::protocol::decode_markers(b.data(), b.size(), m) == core::Status::kOk);
      frames.push_back(m);
    } else if (h.type == core::protocol::MessageType::kNames) {
      core::protocol::MarkerNames names;
      REQUIRE(core::protocol::decode_names(b.data(), b.size(), names) == core::Status::kOk);
      REQUIRE(names.size() == 2);
      CHECK(std::string(names[0].text.data()) == "LASI");
      CHECK(std::string(names[1].text.data()) == "RASI");
      got_names = true;
    } else if (h.type == core::protocol::MessageType::kStats) {
      REQUIRE(core::protocol::decode_stats(b.data(), b.size(), stats) == core::Status::kOk);
      got_stats = true;
    }
  }
  ::kill(pid, SIGTERM);
  int status = 0;
  pid_t waited = 0;
  const auto exit_by = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while ((waited = ::waitpid(pid, &status, WNOHANG)) == 0 &&
         std::chrono::steady_clock::now() < exit_by) {
    drain_notes();  // shutdown still notifies
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  {
    INFO("the daemon exits within 20 s of SIGTERM");
    REQUIRE(waited == pid);
  }
  reaper.reaped = true;
  drain_notes();  // the rest of the notifications
  ::close(nfd);
  std::ifstream lf(log_path);
  std::stringstream log;
  log << lf.rdbuf();
  INFO("daemon log:\n" << log.str());

  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(log.str().find("gaplessd: stopped") != std::string::npos);
  CHECK(log.str().find("cycles=") != std::string::npos);      // the stats thread's line
  CHECK(log.str().find(" late_mean=") != std::string::npos);  // lateness min/mean/p50 too
  CHECK(log.str().find(" late_p50<=") != std::string::npos);
  CHECK(got_names);
  REQUIRE(got_stats);
  INFO("frames dropped from a backlog: " << stats.frames_dropped_backlog);
  REQUIRE(frames.size() == stats.frames_processed);
  CHECK(stats.frames_processed + stats.frames_dropped_backlog == 100);
  CHECK(stats.frames_dropped_backlog <= 10);
  std::uint64_t last = 0;
  for (const core::MarkerFrame& m : frames) {
    CHECK(m.frame_number > last);  // in order, none twice
    last = m.frame_number;
    const auto x = static_cast<float>(m.frame_number);
    REQUIRE(m.markers.size() == 2);
    CHECK(m.markers[0].state == core::MarkerState::kMeasured);
    CHECK(m.markers[0].pos_mm == core::Vec3f(x, 1.0F, 1.5F));
    CHECK(m.markers[1].pos_mm == core::Vec3f(x, 2.0F, 1.5F));
  }
  CHECK(stats.frames_in == 100);
  CHECK(stats.source_frames_ok == 100);
  CHECK(stats.source_malformed == 0);
  CHECK(stats.frame_number == 100);
  bool watchdog = false;
  bool status_line = false;
  for (const std::string& n : notes) {
    watchdog = watchdog || n == "WATCHDOG=1";
    status_line = status_line || (n.rfind("STATUS=", 0) == 0 && n.find("late p50<=") != n.npos);
  }
  CHECK(watchdog);
  CHECK(status_line);
  std::remove(cfg_path.c_str());
  std::remove(log_path.c_str());
  std::remove(notify_path.c_str());
  ::rmdir(dir.c_str());
}
