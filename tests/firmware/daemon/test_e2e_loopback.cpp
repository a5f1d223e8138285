// End to end on loopback with a real recording: `gapless send` (a fake camera system) ->
// `gaplessd --config` (source-id labeler) -> `gapless listen` (recording to .c3d). With no frame
// dropped, the output has every input frame, and each output marker (slot k = the k-th source
// id seen) carries exactly the input column's samples.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "data_dir.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/recording.hpp"

extern char** environ;

namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  REQUIRE(v != nullptr);
  return v;
}

pid_t spawn_sh(const std::string& cmd) {
  const std::string full = "exec " + cmd;
  const char* argv[] = {"/bin/sh", "-c", full.c_str(), nullptr};
  pid_t pid = 0;
  REQUIRE(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char* const*>(argv), environ) ==
          0);
  return pid;
}

int wait_exit(pid_t pid) {
  int st = 0;
  REQUIRE(::waitpid(pid, &st, 0) == pid);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

/// Whether a UDP socket is bound to 127.0.0.1:port (host's /proc, also under qemu-user).
bool udp_bound(std::uint16_t port) {
  char want[32];
  std::snprintf(want, sizeof want, "0100007F:%04X", port);
  return slurp("/proc/net/udp").find(want) != std::string::npos;
}

std::uint16_t free_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0);
  socklen_t len = sizeof sa;
  getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &len);
  ::close(fd);
  return ntohs(sa.sin_port);
}

bool wait_until(const std::function<bool()>& pred, int bound_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(bound_ms);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

}  // namespace

TEST_CASE("gapless send -> gaplessd -> gapless listen reproduces a real walk (source ids)") {
  const std::string in = test_support::data_path(
      "opensim-org+opensim-models/Pipelines/Gait10dof18musc/ExperimentalData/subject01_walk.trc");
  const host_sim::Recording rec = host_sim::io::read_recording(in);
  REQUIRE(rec.frame_count() > 100);
  REQUIRE(rec.marker_count() <= 128);

  char tmpl[] = "/tmp/gapless-e2e-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string cfg = dir + "/gaplessd.toml";
  const std::string out = dir + "/out.c3d";
  const std::uint16_t in_port = free_port();
  const std::uint16_t out_port = free_port();
  const std::uint16_t send_port = free_port();
  std::ofstream(cfg) << "rate_hz = 200\nmarkers = " << rec.marker_count()
                     << "\ninput_timeout_ms = 5000\nstats_interval_s = 0.5\n"
                     << "max_frames_per_cycle = 8\n"
                     << "[input.udp]\nbind = \"127.0.0.1\"\nport = " << in_port
                     << "\nallow = [\"127.0.0.1:" << send_port << "\"]\n"
                     << "[output.udp]\nhost = \"127.0.0.1\"\nport = " << out_port << "\n"
                     << "[realtime]\nmlock = false\n";

  const pid_t daemon =
      spawn_sh(env("GAPLESSD_BIN") + " --config " + cfg + " 2>" + dir + "/gaplessd.log");
  REQUIRE(wait_until([&] { return udp_bound(in_port); }, 20000));
  const pid_t listen = spawn_sh(
      env("GAPLESS_BIN") + " listen udp://127.0.0.1:" + std::to_string(out_port) + " -o " + out +
      " --frames " + std::to_string(rec.frame_count()) + " --seconds 60 2>" + dir + "/listen.log");
  REQUIRE(wait_until([&] { return udp_bound(out_port); }, 20000));
  const pid_t send = spawn_sh(
      env("GAPLESS_BIN") + " send " + in + " --to udp://127.0.0.1:" + std::to_string(in_port) +
      " --bind 127.0.0.1:" + std::to_string(send_port) + " 2>" + dir + "/send.log");
  const int send_rc = wait_exit(send);
  const int listen_rc = wait_exit(listen);
  ::kill(daemon, SIGTERM);
  const int daemon_rc = wait_exit(daemon);
  INFO("send: " << slurp(dir + "/send.log"));
  INFO("listen: " << slurp(dir + "/listen.log"));
  INFO("gaplessd: " << slurp(dir + "/gaplessd.log"));
  CHECK(send_rc == 0);
  CHECK(daemon_rc == 0);
  REQUIRE(listen_rc == 0);
  CHECK(slurp(dir + "/listen.log").find("(0 lost") != std::string::npos);

  const host_sim::Recording got = host_sim::io::read_recording(out);
  REQUIRE(got.frame_count() == rec.frame_count());
  REQUIRE(got.marker_count() == rec.marker_count());
  CHECK(got.names[0] == "M1");
  // Slot k of the source-id labeler = the k-th distinct source id in sending order.
  std::vector<std::size_t> column_of_slot;
  std::vector<bool> seen(rec.marker_count(), false);
  for (std::size_t f = 0; f < rec.frame_count(); ++f) {
    for (std::size_t m = 0; m < rec.marker_count(); ++m) {
      if (rec.has(f, m) && !seen[m]) {
        seen[m] = true;
        column_of_slot.push_back(m);
      }
    }
  }
  std::size_t compared = 0;
  for (std::size_t k = 0; k < column_of_slot.size(); ++k) {
    const std::size_t c = column_of_slot[k];
    for (std::size_t f = 0; f < rec.frame_count(); ++f) {
      INFO("slot " << k << " column " << c << " (" << rec.names[c] << ") frame " << f);
      REQUIRE(got.has(f, k) == rec.has(f, c));
      if (rec.has(f, c)) {
        CHECK((got.pos(f, k) - rec.pos(f, c)).norm() < 1e-3F);
        ++compared;
      }
    }
  }
  CHECK(compared > 1000);
  for (const char* name : {"gaplessd.toml", "out.c3d", "gaplessd.log", "listen.log", "send.log"}) {
    std::remove((dir + "/" + name).c_str());
  }
  ::rmdir(dir.c_str());
}
