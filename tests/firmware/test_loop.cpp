// The firmware loop in virtual time: frames per tick, backlog bound, gaps, input loss and
// recovery, missed deadlines and resync, watchdog kicks, LEDs, and no allocation while running.
#include <catch2/catch.hpp>

#include "alloc_counter.hpp"
#include "core/source_id_labeler.hpp"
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
  void process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
    clock_.advance_us(cost_);
    l_.step(in, out);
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
  CHECK(rig.sink.frames().size() == 8);
  CHECK(rig.watchdog.kicks() == 4);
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
  // Cycle 1 wakes at 5000 and, while it works, frames 2 and 3 arrive and are drained too: it
  // ends at 41000. Resync, not burst: the next wake-up is 45000 (the first boundary ahead), not
  // 10000, 15000, ... in quick succession; cycle 3 is at 50000.
  CHECK(s.cycles == 3);
  CHECK(s.frames_processed == 3);
  CHECK(s.missed_deadlines == 1);
  CHECK(rig.clock.now_us() == 50000);
  CHECK(loop.levels().fault);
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
