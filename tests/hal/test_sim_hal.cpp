#include <catch2/catch.hpp>

#include "hal/sim/recording_sink.hpp"
#include "hal/sim/replay_source.hpp"
#include "hal/sim/virtual_clock.hpp"

TEST_CASE("virtual clock jumps to deadlines and models costs") {
  hal::sim::VirtualClock c(100);
  CHECK(c.now_us() == 100);
  CHECK(c.sleep_until(50) == core::Status::kOk);  // in the past: no jump back
  CHECK(c.now_us() == 100);
  CHECK(c.sleep_until(5000) == core::Status::kOk);
  CHECK(c.now_us() == 5000);
  c.set_wake_latency_us(30);
  CHECK(c.sleep_until(10000) == core::Status::kOk);
  CHECK(c.now_us() == 10030);
  c.set_cost_per_read_us(7);
  CHECK(c.now_us() == 10030);
  CHECK(c.now_us() == 10037);
}

TEST_CASE("replay source delivers frames once their time has come") {
  hal::sim::VirtualClock c(0);
  hal::sim::ReplaySource src(c);
  std::vector<hal::sim::ReplaySource::Timed> frames(3);
  for (std::size_t i = 0; i < 3; ++i) {
    frames[i].deliver_at_us = 1000 * (i + 1);
    frames[i].frame.frame_number = i + 1;
  }
  src.load(std::move(frames));
  core::PointFrame f;
  CHECK(src.poll(f) == core::Status::kNoData);
  c.set_us(2500);
  CHECK(src.poll(f) == core::Status::kOk);
  CHECK(f.frame_number == 1);
  CHECK(src.poll(f) == core::Status::kOk);
  CHECK(f.frame_number == 2);
  CHECK(src.poll(f) == core::Status::kNoData);
  c.set_us(9000);
  CHECK(src.poll(f) == core::Status::kOk);
  CHECK(src.exhausted());
  CHECK(src.counters().frames_ok == 3);
}

TEST_CASE("recording sink never grows past its reservation") {
  hal::sim::RecordingSink sink(2);
  core::MarkerFrame f;
  CHECK(sink.publish(f) == core::Status::kOk);
  CHECK(sink.publish(f) == core::Status::kOk);
  CHECK(sink.publish(f) == core::Status::kFull);
  CHECK(sink.frames().size() == 2);
  CHECK(sink.dropped() == 1);
}

TEST_CASE("recording status output keeps only changes, with their times") {
  hal::sim::VirtualClock c(0);
  hal::sim::RecordingStatusOutput out(c, 8);
  hal::StatusLevels l;
  CHECK(out.show(l) == core::Status::kOk);
  CHECK(out.show(l) == core::Status::kOk);
  c.set_us(40);
  l.fault = true;
  CHECK(out.show(l) == core::Status::kOk);
  REQUIRE(out.changes().size() == 2);
  CHECK(out.changes()[1].t_us == 40);
  CHECK(out.changes()[1].levels.fault);
}
