// `gapless probe-latency` against gaplessd on loopback: with the source-id labeler and with a
// model learned from the probe's own scene (`--write-scene` -> `gapless model`). Checks that the
// frames came back and the report's fields are consistent (counts > 0, p50 <= p99 <= max);
// no latency value is asserted (shared, noisy machine). The run is long and the probe waits 3 s
// for late output so that a slow start (the engine's first identification, an emulator) still
// leaves frames to score.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>

#include "process_helpers.hpp"

namespace {

using test_support::env;
using test_support::free_port;
using test_support::slurp;
using test_support::spawn_sh;
using test_support::udp_bound;
using test_support::wait_exit;
using test_support::wait_until;

/// The number after "key": in a flat JSON text; fails the test when absent.
double field(const std::string& json, const std::string& key) {
  const std::string k = "\"" + key + "\": ";
  const std::size_t at = json.find(k);
  INFO("field " << key << " in " << json);
  REQUIRE(at != std::string::npos);
  return std::strtod(json.c_str() + at + k.size(), nullptr);
}

/// Runs gaplessd (markers slots, or a model) and the probe against it; returns the probe's JSON.
std::string run_probe(const std::string& dir, const std::string& model_line) {
  const std::string cfg = dir + "/gaplessd.toml";
  const std::uint16_t in_port = free_port();
  const std::uint16_t out_port = free_port();
  const std::uint16_t send_port = free_port();
  std::ofstream(cfg) << "rate_hz = 200\nmarkers = 64\n"
                     << model_line << "input_timeout_ms = 5000\nstats_interval_s = 0.5\n"
                     << "[input.udp]\nbind = \"127.0.0.1\"\nport = " << in_port
                     << "\nallow = [\"127.0.0.1:" << send_port << "\"]\n"
                     << "[output.udp]\nhost = \"127.0.0.1\"\nport = " << out_port << "\n"
                     << "[realtime]\nmlock = false\npriority = 0\ncpu = -1\n";
  const pid_t daemon =
      spawn_sh(env("GAPLESSD_BIN") + " --config " + cfg + " 2>" + dir + "/gaplessd.log");
  REQUIRE(wait_until([&] { return udp_bound(in_port); }, 20000));
  const pid_t probe = spawn_sh(env("GAPLESS_BIN") +
                               " probe-latency --to udp://127.0.0.1:" + std::to_string(in_port) +
                               " --from udp://127.0.0.1:" + std::to_string(out_port) +
                               " --bind 127.0.0.1:" + std::to_string(send_port) +
                               " --markers 64 --seconds 4 --linger 3 --warmup 40 --json " + dir +
                               "/probe.json >" + dir + "/probe.out 2>&1");
  const int probe_rc = wait_exit(probe);
  ::kill(daemon, SIGTERM);
  const int daemon_rc = wait_exit(daemon);
  INFO("probe: " << slurp(dir + "/probe.out"));
  INFO("gaplessd: " << slurp(dir + "/gaplessd.log"));
  CHECK(daemon_rc == 0);
  REQUIRE(probe_rc == 0);
  return slurp(dir + "/probe.json");
}

void check_report(const std::string& js) {
  INFO(js);
  CHECK(field(js, "sent") == 800);
  CHECK(field(js, "matched") > 0);
  CHECK(field(js, "matched") <= 800);
  CHECK(field(js, "scored") > 0);
  CHECK(field(js, "duplicates") == 0);
  CHECK(field(js, "markers") == 64);
  CHECK(field(js, "stats_messages") > 0);
  const std::size_t lat = js.find("\"user_latency_us\"");
  REQUIRE(lat != std::string::npos);
  const std::string user = js.substr(lat);
  CHECK(field(user, "min") >= 0.0);
  CHECK(field(user, "p50") >= field(user, "min"));
  CHECK(field(user, "p99") >= field(user, "p50"));
  CHECK(field(user, "max") >= field(user, "p99"));
}

}  // namespace

TEST_CASE("probe-latency against gaplessd with the source-id labeler") {
  char tmpl[] = "/tmp/gapless-probe-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  check_report(run_probe(dir, ""));
  for (const char* name : {"gaplessd.toml", "gaplessd.log", "probe.json", "probe.out"}) {
    std::remove((dir + "/" + name).c_str());
  }
  ::rmdir(dir.c_str());
}

TEST_CASE("probe-latency against gaplessd running the engine on a model of the probe's scene") {
  char tmpl[] = "/tmp/gapless-probe-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string scene = dir + "/scene.c3d";
  const std::string model = dir + "/model.toml";
  REQUIRE(std::system((env("GAPLESS_BIN") + " probe-latency --write-scene " + scene +
                       " --markers 64 --scene-frames 1000 2>/dev/null")
                          .c_str()) == 0);
  REQUIRE(std::system((env("GAPLESS_BIN") + " model " + scene + " -o " + model + " >/dev/null 2>&1")
                          .c_str()) == 0);
  check_report(run_probe(dir, "model = \"" + model + "\"\n"));
  for (const char* name :
       {"gaplessd.toml", "gaplessd.log", "probe.json", "probe.out", "scene.c3d", "model.toml"}) {
    std::remove((dir + "/" + name).c_str());
  }
  ::rmdir(dir.c_str());
}
