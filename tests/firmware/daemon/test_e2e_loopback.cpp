// End to end on loopback with a real recording: `gapless send` (a fake camera system) ->
// `gaplessd --config` -> `gapless listen` (recording to .c3d).
// - Source-id labeler (no model): with no frame dropped, the output has every input frame, and
//   each output marker (slot k = the k-th source id seen) carries exactly the input column's
//   samples.
// - Engine (a model learned by `gapless model` from the same real recording, lag 0 and lag N):
//   the stream output equals `gapless clean --mode realtime [--lag N]` on the same input (same
//   names in the same order, same states, positions within float tolerance), provided gaplessd
//   saw every frame (its final stats line is checked; a lossy run fails loudly, it is not
//   compared). No accuracy number is asserted: only that the box and the offline tool agree.
// - `gapless send --faults`: dropped frames arrive as frame-number gaps, ghosts as extra points.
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
#include "host_sim/engine/sim.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/recording.hpp"
#include "process_helpers.hpp"

namespace {

using test_support::env;
using test_support::free_port;
using test_support::slurp;
using test_support::spawn_sh;
using test_support::udp_bound;
using test_support::wait_exit;
using test_support::wait_until;

int run_sh(const std::string& cmd) {
  return wait_exit(spawn_sh(cmd));
}

/// The value of `key=` in the last line of `log` that has it (gaplessd's stats lines); -1 none.
long long stat_field(const std::string& log, const std::string& key) {
  const std::size_t at = log.rfind(" " + key + "=");
  if (at == std::string::npos) {
    return -1;
  }
  return std::atoll(log.c_str() + at + key.size() + 2);
}

struct Pipeline {
  std::string dir;
  std::string out;  // what `gapless listen` wrote
  int send_rc = -1;
  int listen_rc = -1;
  int daemon_rc = -1;
  std::string send_log;
  std::string listen_log;
  std::string daemon_log;
};

const std::string kWalk =
    "opensim-org+opensim-models/Pipelines/Gait10dof18musc/ExperimentalData/subject01_walk.trc";

std::string make_dir() {
  char tmpl[] = "/tmp/gapless-e2e-XXXXXX";
  const char* d = mkdtemp(tmpl);
  REQUIRE(d != nullptr);
  return d;
}

/// send IN (+ send_args) -> gaplessd (config `settings` + loopback ports) -> listen (stops after
/// listen_frames frames or 60 s). The daemon is stopped with SIGTERM after the listener ends.
Pipeline run_pipeline(const std::string& dir, const std::string& in, const std::string& settings,
                      const std::string& send_args, std::size_t listen_frames) {
  Pipeline p;
  p.dir = dir;
  p.out = dir + "/stream.c3d";
  const std::string cfg = dir + "/gaplessd.toml";
  const std::uint16_t in_port = free_port();
  const std::uint16_t out_port = free_port();
  const std::uint16_t send_port = free_port();
  std::ofstream(cfg) << settings << "\ninput_timeout_ms = 5000\nstats_interval_s = 0.5\n"
                     << "max_frames_per_cycle = 8\n"
                     << "[input.udp]\nbind = \"127.0.0.1\"\nport = " << in_port
                     << "\nallow = [\"127.0.0.1:" << send_port << "\"]\n"
                     << "[output.udp]\nhost = \"127.0.0.1\"\nport = " << out_port << "\n"
                     << "[realtime]\nmlock = false\n";
  const pid_t daemon =
      spawn_sh(env("GAPLESSD_BIN") + " --config " + cfg + " 2>" + dir + "/gaplessd.log");
  if (!wait_until([&] { return udp_bound(in_port); }, 20000)) {
    ::kill(daemon, SIGTERM);
    p.daemon_rc = wait_exit(daemon);
    p.daemon_log = slurp(dir + "/gaplessd.log");
    return p;
  }
  const pid_t listen = spawn_sh(
      env("GAPLESS_BIN") + " listen udp://127.0.0.1:" + std::to_string(out_port) + " -o " + p.out +
      " --frames " + std::to_string(listen_frames) + " --seconds 60 2>" + dir + "/listen.log");
  REQUIRE(wait_until([&] { return udp_bound(out_port); }, 20000));
  p.send_rc = run_sh(env("GAPLESS_BIN") + " send " + in + " --to udp://127.0.0.1:" +
                     std::to_string(in_port) + " --bind 127.0.0.1:" + std::to_string(send_port) +
                     " " + send_args + " 2>" + dir + "/send.log");
  p.listen_rc = wait_exit(listen);
  ::kill(daemon, SIGTERM);
  p.daemon_rc = wait_exit(daemon);
  p.send_log = slurp(dir + "/send.log");
  p.listen_log = slurp(dir + "/listen.log");
  p.daemon_log = slurp(dir + "/gaplessd.log");
  return p;
}

void remove_dir(const std::string& dir) {
  REQUIRE(run_sh("rm -rf " + dir) == 0);
}

/// The engine run through the box equals `gapless clean` on the same input.
void check_engine_equals_clean(int lag) {
  const std::string in = test_support::data_path(kWalk);
  const host_sim::Recording rec = host_sim::io::read_recording(in);
  REQUIRE(rec.frame_count() > 100);
  const std::string dir = make_dir();
  const std::string model = dir + "/model.toml";
  const std::string clean = dir + "/clean.c3d";
  const std::string g = env("GAPLESS_BIN");
  REQUIRE(run_sh(g + " model " + in + " -o " + model + " >" + dir + "/model.log 2>&1") == 0);
  REQUIRE(run_sh(g + " clean " + in + " -o " + clean + " --model " + model +
                 " --mode realtime --scratch-step-work 30000 --lag " + std::to_string(lag) + " >" +
                 dir + "/clean.log 2>&1") == 0);
  const host_sim::Recording want = host_sim::io::read_recording(clean);
  REQUIRE(want.frame_count() == rec.frame_count());

  // gaplessd holds the last `lag` frames back (a live stream never ends), so the listener
  // gets frame_count - lag frames.
  const std::size_t expect_frames = rec.frame_count() - static_cast<std::size_t>(lag);
  std::ostringstream settings;
  // A small share of the search from scratch per frame on both sides: the start-up search
  // spreads over several frames in the box as in `clean`.
  settings << "rate_hz = " << rec.rate_hz << "\nmodel = \"" << model << "\"\nlag_frames = " << lag
           << "\nscratch_step_work = 30000";
  const Pipeline p = run_pipeline(dir, in, settings.str(), "", expect_frames);
  INFO("send: " << p.send_log);
  INFO("listen: " << p.listen_log);
  INFO("gaplessd: " << p.daemon_log);
  CHECK(p.daemon_log.find("gaplessd: engine: model") != std::string::npos);
  REQUIRE(p.send_rc == 0);
  REQUIRE(p.daemon_rc == 0);
  REQUIRE(p.listen_rc == 0);
  // Every frame must have reached the engine; otherwise the two paths saw different inputs
  // and nothing can be compared: fail loudly.
  const auto frames = static_cast<long long>(rec.frame_count());
  REQUIRE(stat_field(p.daemon_log, "frames_in") == frames);
  REQUIRE(stat_field(p.daemon_log, "processed") == frames);
  REQUIRE(stat_field(p.daemon_log, "dropped_backlog") == 0);
  REQUIRE(stat_field(p.daemon_log, "missing") == 0);
  REQUIRE(stat_field(p.daemon_log, "ring_overflow") == 0);
  REQUIRE(p.listen_log.find("(0 lost") != std::string::npos);
  REQUIRE(p.listen_log.find("named from the stream's names message") != std::string::npos);

  const host_sim::Recording got = host_sim::io::read_recording(p.out);
  REQUIRE(got.frame_count() == expect_frames);
  REQUIRE(got.first_frame == 1);
  REQUIRE(got.marker_count() == want.marker_count());
  for (std::size_t m = 0; m < want.marker_count(); ++m) {
    REQUIRE(got.names[m] == want.names[m]);
  }
  std::size_t compared = 0;
  std::size_t filled = 0;
  for (std::size_t f = 0; f < expect_frames; ++f) {
    for (std::size_t m = 0; m < want.marker_count(); ++m) {
      INFO("frame " << f << " marker " << want.names[m]);
      REQUIRE(got.state(f, m) == want.state(f, m));
      if (want.has(f, m)) {
        REQUIRE((got.pos(f, m) - want.pos(f, m)).norm() < 1e-3F);
        ++compared;
        filled += want.state(f, m) == host_sim::SampleState::kFilled ? 1U : 0U;
      }
    }
  }
  CHECK(compared > 1000);
  INFO("filled samples compared: " << filled);
  remove_dir(dir);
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

TEST_CASE("gaplessd with a model equals gapless clean --mode realtime on a real walk (lag 0)") {
  check_engine_equals_clean(0);
}

TEST_CASE("gaplessd lag_frames = N equals gapless clean --lag N on a real walk") {
  check_engine_equals_clean(7);
}

TEST_CASE("gapless send --faults: dropped frames are frame-number gaps, ghosts extra points") {
  const std::string in = test_support::data_path(kWalk);
  const host_sim::Recording rec = host_sim::io::read_recording(in);
  const std::string dir = make_dir();
  const std::string profile = dir + "/faults.toml";
  // Only the faults this test can see without a model: dropped frames and ghosts (with their
  // own new source ids); no occlusion, anonymity or swap, so every true point keeps its id.
  std::ofstream(profile) << "occlusion_rate_per_s = 0\nanonymous_share = 0\n"
                         << "new_id_on_reappearance = false\nswap_probability = 0\n"
                         << "ghost_rate_per_s = 8\nghost_min_frames = 2\nghost_max_frames = 20\n"
                         << "drop_frame_probability = 0.05\n";
  const std::uint64_t seed = 11;
  // The same injection, computed here: which frames are dropped, which points each frame has.
  std::vector<int> columns(rec.marker_count());
  for (std::size_t c = 0; c < columns.size(); ++c) {
    columns[c] = static_cast<int>(c);
  }
  const host_sim::engine::SimInput expect = host_sim::engine::inject_faults(
      rec, columns, host_sim::engine::read_fault_profile(profile), seed);
  REQUIRE(expect.dropped_frames > 0);
  REQUIRE(expect.ghost_points > 0);
  REQUIRE_FALSE(expect.frames.back().dropped);  // the listener's span ends at the last frame
  const std::size_t sent = rec.frame_count() - expect.dropped_frames;

  const Pipeline p =
      run_pipeline(dir, in, "rate_hz = " + std::to_string(rec.rate_hz) + "\nmarkers = 128",
                   "--faults " + profile + " --seed " + std::to_string(seed), sent);
  INFO("send: " << p.send_log);
  INFO("listen: " << p.listen_log);
  INFO("gaplessd: " << p.daemon_log);
  REQUIRE(p.send_rc == 0);
  REQUIRE(p.daemon_rc == 0);
  REQUIRE(p.listen_rc == 0);
  CHECK(p.send_log.find(std::to_string(expect.dropped_frames) + " frames dropped") !=
        std::string::npos);
  // gaplessd saw every sent frame and counted the never-sent ones as missing (frame gaps).
  REQUIRE(stat_field(p.daemon_log, "frames_in") == static_cast<long long>(sent));
  CHECK(stat_field(p.daemon_log, "missing") == static_cast<long long>(expect.dropped_frames));
  CHECK(p.listen_log.find("(" + std::to_string(expect.dropped_frames) + " lost") !=
        std::string::npos);

  const host_sim::Recording got = host_sim::io::read_recording(p.out);
  REQUIRE(got.frame_count() == rec.frame_count());
  std::size_t ghosts_seen = 0;
  for (std::size_t f = 0; f < rec.frame_count(); ++f) {
    const host_sim::engine::SimFrame& sf = expect.frames[f];
    std::size_t have = 0;
    for (std::size_t m = 0; m < got.marker_count(); ++m) {
      have += got.has(f, m) ? 1U : 0U;
    }
    INFO("frame " << f);
    if (sf.dropped) {
      CHECK(have == 0);  // never received: all missing
      continue;
    }
    // Every injected point (true markers and ghosts) is an output sample of the labeler.
    REQUIRE(have == sf.points.size());
    for (std::size_t k = 0; k < sf.points.size(); ++k) {
      bool found = false;
      for (std::size_t m = 0; m < got.marker_count() && !found; ++m) {
        found = got.has(f, m) && (got.pos(f, m) - sf.points[k].pos_mm).norm() < 1e-3F;
      }
      CHECK(found);
      ghosts_seen += sf.truth[k] == -1 ? 1U : 0U;
    }
  }
  CHECK(ghosts_seen == expect.ghost_points);
  remove_dir(dir);
}
