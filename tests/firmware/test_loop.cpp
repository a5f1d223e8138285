// The firmware loop in virtual time: frames per tick, backlog bound, gaps, input loss and
// recovery, missed deadlines and resync, watchdog kicks, LEDs, and no allocation while running.
#include <signal.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <csignal>

#include "alloc_counter.hpp"
#include "core/source_id_labeler.hpp"
#include "firmware/engine_processor.hpp"
#include "firmware/loop.hpp"
#include "hal/sim/recording_sink.hpp"
#include "hal/sim/replay_source.hpp"
#include "hal/sim/virtual_clock.hpp"

namespace {

class Labeler final : public firmware::FrameProcessor {
 public:
  explicit Labeler(hal::sim::VirtualClock& c, std::uint64_t cost_us = 0)
      : clock_(c), cost_(cost_us) {
    (void)l_.configure(1);
  }
  bool process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
    clock_.advance_us(cost_);
    l_.step(in, out);
    return true;
  }

 private:
  hal::sim::VirtualClock& clock_;
  std::uint64_t cost_;
  core::SourceIdLabeler l_;
};

struct Rig {
  explicit Rig(std::uint64_t cost_us = 0, std::size_t n_out = 20000)
      : source(clock), sink(n_out), leds(clock, 20000), proc(clock, cost_us) {}
  void load(const std::vector<std::pair<std::uint64_t, std::uint64_t>>& at_and_number) {
    std::vector<hal::sim::ReplaySource::Timed> v;
    for (auto [at, num] : at_and_number) {
      hal::sim::ReplaySource::Timed t;
      t.deliver_at_us = at;
      t.frame.frame_number = num;
      core::Point p;
      p.source_id = 1;
      (void)t.frame.points.push_back(p);
      v.push_back(t);
    }
    source.load(std::move(v));
  }
  hal::sim::VirtualClock clock{0};
  hal::sim::ReplaySource source;
  hal::sim::RecordingSink sink;
  hal::sim::RecordingStatusOutput leds;
  hal::sim::CountingWatchdog watchdog;
  Labeler proc;
};

}  // namespace

TEST_CASE("loop processes 0, 1 or several frames per tick, bounded, counting the rest") {
  Rig rig;
  // Cycle deadlines at 5000, 10000, ... Frame 1 before the first, none for the second,
  // frames 2..4 before the third, frames 5..10 (six) before the fourth.
  rig.load({{100, 1},
            {9000, 2},
            {9100, 3},
            {9200, 4},
            {14000, 5},
            {14001, 6},
            {14002, 7},
            {14003, 8},
            {14004, 9},
            {14005, 10}});
  firmware::LoopConfig cfg;
  cfg.max_frames_per_cycle = 4;
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, rig.proc, cfg);
  loop.run(4);
  const auto& s = loop.stats();
  CHECK(s.cycles == 4);
  CHECK(s.frames_in == 10);
  CHECK(s.frames_processed == 8);
  CHECK(s.frames_dropped_backlog == 2);
  CHECK(s.missed_deadlines == 0);
  REQUIRE(rig.sink.frames().size() == 8);
  CHECK(s.frames_published == 8);
  CHECK(rig.watchdog.kicks() == 4);
  // Of the six frames waiting for the fourth cycle the newest four were processed.
  const std::uint64_t expect[] = {1, 2, 3, 4, 7, 8, 9, 10};
  for (std::size_t i = 0; i < 8; ++i) {
    CHECK(rig.sink.frames()[i].frame_number == expect[i]);
  }
}

TEST_CASE("a processor with an output lag publishes only what it produced") {
  // A stand-in for EngineProcessor with lag 2: nothing for the first two frames, then the
  // frame two back (by number) for each input frame.
  class Lagged final : public firmware::FrameProcessor {
   public:
    bool process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
      if (++seen_ <= 2) {
        return false;
      }
      out.frame_number = in.frame_number - 2;
      return true;
    }

   private:
    int seen_ = 0;
  };
  Rig rig;
  rig.load({{100, 1}, {5100, 2}, {10100, 3}, {15100, 4}, {20100, 5}});
  Lagged lagged;
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, lagged, {});
  loop.run(5);
  CHECK(loop.stats().frames_processed == 5);
  CHECK(loop.stats().frames_published == 3);
  REQUIRE(rig.sink.frames().size() == 3);
  CHECK(rig.sink.frames()[0].frame_number == 1);
  CHECK(rig.sink.frames()[2].frame_number == 3);
}

TEST_CASE("frame-number gaps and out-of-order frames are counted") {
  Rig rig;
  rig.load({{100, 1}, {5100, 2}, {10100, 5}, {10200, 4}, {15100, 6}});
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, rig.proc, {});
  loop.run(4);
  CHECK(loop.stats().frames_missing == 2);  // 3 and 4 (4 came late, out of order)
  CHECK(loop.stats().frames_out_of_order == 1);
  CHECK(loop.stats().frames_processed == 4);
}

TEST_CASE("input silence shows as input lost and recovers by itself") {
  Rig rig;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> f;
  std::uint64_t n = 1;
  for (std::uint64_t t = 4000; t < 500'000; t += 5000) {
    f.push_back({t, n++});
  }
  for (std::uint64_t t = 1'500'000; t < 2'000'000; t += 5000) {  // 1 s of silence before this
    f.push_back({t, n++});
  }
  rig.load(f);
  firmware::LoopConfig cfg;
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, rig.proc, cfg);
  CHECK(loop.stats().input_lost);  // nothing yet
  loop.run(200);                   // up to 1.0 s: silence since 0.5 s
  CHECK(loop.stats().input_lost);
  CHECK(loop.stats().input_lost_events == 1);
  CHECK(loop.levels().fault);
  CHECK_FALSE(loop.levels().heartbeat);
  loop.run(200);  // frames again from 1.5 s
  CHECK_FALSE(loop.stats().input_lost);
  CHECK(loop.levels().tracking);  // one marker, measured
}

TEST_CASE("a slow step overruns, misses deadlines and the schedule resynchronises") {
  Rig rig(/*cost_us=*/12000);  // each frame takes 12 ms against a 5 ms period
  rig.load({{100, 1}, {5100, 2}, {10100, 3}});
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, rig.proc, {});
  loop.run(3);
  const auto& s = loop.stats();
  CHECK(s.overruns >= 1);
  CHECK(s.missed_deadlines >= 1);
  // Cycle 1 wakes at 5000 with frame 1 drained and ends at 17000 (frames 2 and 3 arrive
  // meanwhile and wait). Resync, not burst: the next wake-up is 20000 (the first boundary
  // ahead), not 10000, 15000 in quick succession; cycle 2 processes frames 2 and 3 and ends at
  // 44000; cycle 3 wakes at 45000 with nothing to do.
  CHECK(s.cycles == 3);
  CHECK(s.frames_processed == 3);
  CHECK(s.missed_deadlines == 2);
  CHECK(rig.clock.now_us() == 45000);
  CHECK(loop.levels().fault);
  // The work itself was slow: the CPU time exceeded the budget as well.
  CHECK(s.overruns_cpu == s.overruns);
  CHECK(s.process_cpu_us.max() >= 12000);
}

TEST_CASE("an overrun while the thread is not running is told apart from slow work") {
  // A processor that does 100 us of work; on frame 2 the thread is stalled 3 ms in the middle
  // (preempted), on frame 4 the work itself takes 3 ms.
  class Stalling final : public firmware::FrameProcessor {
   public:
    explicit Stalling(hal::sim::VirtualClock& c) : clock_(c) {}
    bool process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
      clock_.advance_us(in.frame_number == 4 ? 3000 : 100);
      if (in.frame_number == 2) {
        clock_.stall_us(3000);
      }
      out.frame_number = in.frame_number;
      return true;
    }

   private:
    hal::sim::VirtualClock& clock_;
  };
  Rig rig;
  rig.load({{4000, 1}, {9000, 2}, {14000, 3}, {19000, 4}, {24000, 5}});  // one per cycle
  Stalling proc(rig.clock);
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, proc, {});
  loop.run(5);
  const auto& s = loop.stats();
  CHECK(s.frames_processed == 5);
  CHECK(s.overruns == 2);      // frames 2 and 4: 3.1 ms and 3 ms of wall time, budget 2 ms
  CHECK(s.overruns_cpu == 1);  // only frame 4's CPU time exceeded it
  CHECK(s.process_us.max() == 3100);
  CHECK(s.process_cpu_us.max() == 3000);
  CHECK(s.process_cpu_us.count() == 5);
}

TEST_CASE("heartbeat blinks while healthy; frame pulse marks processing cycles") {
  Rig rig;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> f;
  for (std::uint64_t i = 0; i < 400; ++i) {
    f.push_back({4000 + 5000 * i, i + 1});
  }
  rig.load(f);
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, rig.proc, {});
  loop.run(400);
  std::size_t heartbeat_edges = 0;
  bool last = false;
  for (const auto& c : rig.leds.changes()) {
    if (c.levels.heartbeat != last) {
      ++heartbeat_edges;
      last = c.levels.heartbeat;
    }
  }
  CHECK(heartbeat_edges >= 6);  // 2 s at a 250 ms half period
  CHECK(loop.levels().frame_pulse);
}

TEST_CASE("no allocation while the loop runs 10000 cycles") {
  Rig rig(0, 10050);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> f;
  for (std::uint64_t i = 0; i < 10000; ++i) {
    f.push_back({4000 + 5000 * i, i + 1});
  }
  rig.load(f);
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, rig.proc, {});
  alloc_counter::arm();
  loop.run(10000);
  const auto allocs = alloc_counter::disarm();
  CHECK(allocs == 0);
  CHECK(loop.stats().frames_processed == 10000);
}

TEST_CASE("the engine processor in the loop: lag N publishes N frames fewer, no allocation") {
  // Four markers on one rigid body moving on a circle; the model is built by hand.
  static core::engine::MarkerModel model;
  const char* names[] = {"A", "B", "C", "D"};
  const core::Vec3f layout[] = {{-50, -30, 0}, {50, -30, 0}, {50, 30, 0}, {-50, 30, 10}};
  for (const char* n : names) {
    REQUIRE(model.add_marker(n) == core::Status::kOk);
  }
  const core::engine::MarkerIndex members[] = {0, 1, 2, 3};
  REQUIRE(model.add_cluster(members, layout, 4) == core::Status::kOk);
  for (core::engine::MarkerIndex a = 0; a < 4; ++a) {
    for (core::engine::MarkerIndex b = static_cast<core::engine::MarkerIndex>(a + 1); b < 4; ++b) {
      REQUIRE(model.add_constraint(a, b, (layout[a] - layout[b]).norm(), 0.5F) ==
              core::Status::kOk);
    }
  }
  model.noise_mm = 0.5F;
  model.rate_hz = 200.0F;
  model.extent_mm = 150.0F;
  REQUIRE(model.validate() == core::Status::kOk);

  constexpr int kLag = 5;
  constexpr std::uint64_t kFrames = 10000;
  static firmware::EngineProcessor engine;  // ~1.7 MB
  core::engine::EngineConfig ec;
  ec.rate_hz = 200.0F;
  REQUIRE(engine.configure(model, ec, kLag) == core::Status::kOk);
  Rig rig(0, kFrames + 50);
  std::vector<hal::sim::ReplaySource::Timed> v;
  v.reserve(kFrames);
  for (std::uint64_t i = 0; i < kFrames; ++i) {
    hal::sim::ReplaySource::Timed t;
    t.deliver_at_us = 4000 + 5000 * i;
    t.frame.frame_number = i + 1;
    t.frame.stamp_us = 5000 * i;
    const float a = 0.002F * static_cast<float>(i);
    const core::Vec3f c(300.0F * std::cos(a), 300.0F * std::sin(a), 1000.0F);
    for (std::uint32_t k = 0; k < 4; ++k) {
      core::Point p;
      p.pos_mm = c + layout[k];
      p.source_id = k + 1;
      (void)t.frame.points.push_back(p);
    }
    v.push_back(t);
  }
  rig.source.load(std::move(v));
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, engine, {});
  alloc_counter::arm();
  loop.run(kFrames);
  const auto allocs = alloc_counter::disarm();
  CHECK(allocs == 0);
  CHECK(loop.stats().frames_processed == kFrames);
  CHECK(loop.stats().frames_published == kFrames - kLag);
  REQUIRE(rig.sink.frames().size() == kFrames - kLag);
  // N frames late: the last published frame is the one kLag frames before the last input.
  CHECK(rig.sink.frames().back().frame_number == kFrames - kLag);
  CHECK(rig.sink.frames().front().frame_number == 1);
  // Identified and measured once running (the first frames may still be identifying).
  const core::MarkerFrame& last = rig.sink.frames().back();
  REQUIRE(last.markers.size() == 4);
  std::size_t measured = 0;
  for (const core::MarkerSample& m : last.markers) {
    measured += m.state == core::MarkerState::kMeasured ? 1U : 0U;
  }
  CHECK(measured == 4);
}

namespace {
firmware::Loop* g_signal_loop = nullptr;
extern "C" void stop_from_signal(int /*sig*/) {
  if (g_signal_loop != nullptr) {
    g_signal_loop->request_stop();
  }
}
// Raises SIGUSR1 from inside the loop thread's cycle, as a SIGTERM to gaplessd would interrupt it.
class RaisingProcessor final : public firmware::FrameProcessor {
 public:
  bool process(const core::PointFrame& /*in*/, core::MarkerFrame& /*out*/) noexcept override {
    (void)std::raise(SIGUSR1);
    return false;
  }
};
}  // namespace

TEST_CASE("request_stop from a signal handler ends run() after the current cycle") {
  Rig rig;
  rig.load({{12000, 1}});  // arrives before the third deadline
  RaisingProcessor proc;
  firmware::Loop loop(rig.clock, rig.source, rig.sink, rig.leds, rig.watchdog, proc, {});
  g_signal_loop = &loop;
  struct sigaction sa {};
  sa.sa_handler = stop_from_signal;
  struct sigaction old {};
  REQUIRE(::sigaction(SIGUSR1, &sa, &old) == 0);
  loop.run(100000);
  REQUIRE(::sigaction(SIGUSR1, &old, nullptr) == 0);
  g_signal_loop = nullptr;
  CHECK(loop.stats().cycles == 3);
  CHECK(loop.stats().frames_processed == 1);
  loop.run(5);  // the stop request stays set: nothing more runs
  CHECK(loop.stats().cycles == 3);
}
