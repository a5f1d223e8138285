// Shared by the loop-identity tests: runs a simulator input through the engine directly (a
// LaggedEngine stepped frame by frame over the delivered frames, then flushed, as sim.cpp did)
// and through the firmware loop over the simulated HAL (host_sim::engine::run_in_loop), and
// requires the same output frames bit for bit (frame numbers, stamps, health, counters, every
// marker's position bits, state and expected error) and the same emitted input points.
#pragma once

#include <catch2/catch.hpp>
#include <cstring>
#include <memory>
#include <vector>

#include "core/engine/lagged_engine.hpp"
#include "host_sim/engine/loop_run.hpp"
#include "host_sim/engine/sim.hpp"

namespace identity {

struct Run {
  std::vector<core::MarkerFrame> frames;
  std::vector<std::vector<int>> points;
  std::vector<std::size_t> input_index;
};

inline Run direct(const core::engine::MarkerModel& model, const core::engine::EngineConfig& cfg,
                  int lag, const host_sim::engine::SimInput& input) {
  Run r;
  auto eng = std::make_unique<core::engine::LaggedEngine>();
  REQUIRE(eng->configure(model, cfg, lag) == core::Status::kOk);
  auto pf = std::make_unique<core::PointFrame>();
  auto out = std::make_unique<core::MarkerFrame>();
  std::vector<std::size_t> fed;
  auto take = [&](const core::MarkerFrame& mf) {
    std::vector<int> p(model.marker_count);
    for (std::size_t m = 0; m < p.size(); ++m) {
      p[m] = eng->emitted_point(m);
    }
    r.frames.push_back(mf);
    r.points.push_back(std::move(p));
    r.input_index.push_back(fed[r.input_index.size()]);
  };
  for (std::size_t f = 0; f < input.frames.size(); ++f) {
    const host_sim::engine::SimFrame& sf = input.frames[f];
    if (sf.dropped) {
      continue;
    }
    pf->frame_number = sf.frame_number;
    pf->stamp_us = sf.stamp_us;
    pf->points.clear();
    for (const core::Point& p : sf.points) {
      if (pf->points.push_back(p) != core::Status::kOk) {
        break;
      }
    }
    fed.push_back(f);
    *out = core::MarkerFrame{};
    if (eng->step(*pf, *out)) {
      take(*out);
    }
  }
  while (eng->flush(*out)) {
    take(*out);
  }
  return r;
}

inline Run through_loop(const core::engine::MarkerModel& model,
                        const core::engine::EngineConfig& cfg, int lag,
                        const host_sim::engine::SimInput& input,
                        host_sim::engine::LoopRunResult& result) {
  Run r;
  result =
      host_sim::engine::run_in_loop(model, cfg, lag, input,
                                    [&](const core::MarkerFrame& mf, std::size_t f,
                                        const firmware::EngineProcessor& proc, double /*step_us*/) {
                                      std::vector<int> p(model.marker_count);
                                      for (std::size_t m = 0; m < p.size(); ++m) {
                                        p[m] = proc.engine().emitted_point(m);
                                      }
                                      r.frames.push_back(mf);
                                      r.points.push_back(std::move(p));
                                      r.input_index.push_back(f);
                                    });
  return r;
}

inline bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// Runs both and compares; returns the number of marker samples compared.
inline std::size_t require_identical(const core::engine::MarkerModel& model,
                                     const core::engine::EngineConfig& cfg, int lag,
                                     const host_sim::engine::SimInput& input) {
  const Run a = direct(model, cfg, lag, input);
  host_sim::engine::LoopRunResult lr;
  const Run b = through_loop(model, cfg, lag, input, lr);
  std::size_t delivered = 0;
  for (const host_sim::engine::SimFrame& sf : input.frames) {
    delivered += sf.dropped ? 0U : 1U;
  }
  INFO("lag " << lag);
  REQUIRE(a.frames.size() == delivered);
  REQUIRE(b.frames.size() == a.frames.size());
  CHECK(lr.outputs == b.frames.size());
  CHECK(lr.flushed == static_cast<std::size_t>(lag));
  CHECK(lr.loop.frames_processed == delivered);
  CHECK(lr.loop.frames_published == delivered - static_cast<std::size_t>(lag));
  std::size_t samples = 0;
  for (std::size_t k = 0; k < a.frames.size(); ++k) {
    const core::MarkerFrame& x = a.frames[k];
    const core::MarkerFrame& y = b.frames[k];
    INFO("output " << k << " frame number " << x.frame_number);
    REQUIRE(y.frame_number == x.frame_number);
    REQUIRE(y.stamp_us == x.stamp_us);
    REQUIRE(b.input_index[k] == a.input_index[k]);
    REQUIRE(y.health == x.health);
    REQUIRE(y.counters.ghosts_rejected == x.counters.ghosts_rejected);
    REQUIRE(y.counters.unassigned_points == x.counters.unassigned_points);
    REQUIRE(y.counters.new_tracks == x.counters.new_tracks);
    REQUIRE(y.counters.swaps_repaired == x.counters.swaps_repaired);
    REQUIRE(y.counters.relabels == x.counters.relabels);
    REQUIRE(y.markers.size() == x.markers.size());
    REQUIRE(b.points[k] == a.points[k]);
    for (std::size_t m = 0; m < x.markers.size(); ++m) {
      INFO("marker " << m);
      REQUIRE(y.markers[m].state == x.markers[m].state);
      for (int d = 0; d < 3; ++d) {
        REQUIRE(same_bits(y.markers[m].pos_mm[d], x.markers[m].pos_mm[d]));
      }
      REQUIRE(same_bits(y.markers[m].expected_error_mm, x.markers[m].expected_error_mm));
      ++samples;
    }
  }
  return samples;
}

}  // namespace identity
