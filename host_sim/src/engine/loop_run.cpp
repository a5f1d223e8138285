#include "host_sim/engine/loop_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "hal/sim/recording_sink.hpp"
#include "hal/sim/replay_source.hpp"
#include "hal/sim/virtual_clock.hpp"
#include "host_sim/error.hpp"

namespace host_sim::engine {
namespace {

// Forwards to the engine processor and hands each produced frame to the caller while the
// engine's per-frame introspection is still valid. Host side: may allocate through the callback.
class ObservedProcessor final : public firmware::FrameProcessor {
 public:
  ObservedProcessor(firmware::EngineProcessor& p, const std::vector<std::uint64_t>& numbers,
                    const LoopOutputFn& fn)
      : p_(p), numbers_(numbers), fn_(fn) {}

  bool process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
    const auto t0 = std::chrono::steady_clock::now();
    const bool produced = p_.process(in, out);
    const auto t1 = std::chrono::steady_clock::now();
    if (produced) {
      fn_(out, index_of(out.frame_number), p_,
          std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    return produced;
  }

  /// Input frame index of a frame number (frames were loaded in increasing number order).
  [[nodiscard]] std::size_t index_of(std::uint64_t frame_number) const noexcept {
    const auto it = std::lower_bound(numbers_.begin(), numbers_.end(), frame_number);
    return static_cast<std::size_t>(it - numbers_.begin());
  }

 private:
  firmware::EngineProcessor& p_;
  const std::vector<std::uint64_t>& numbers_;
  const LoopOutputFn& fn_;
};

}  // namespace

LoopRunResult run_in_loop(const core::engine::MarkerModel& model,
                          const core::engine::EngineConfig& config, int lag_frames,
                          const SimInput& input, const LoopOutputFn& on_output,
                          std::uint64_t period_us) {
  if (period_us == 0) {
    if (!(config.rate_hz > 0.0F)) {
      throw Error("sim: engine rate_hz must be > 0");
    }
    period_us = static_cast<std::uint64_t>(std::llround(1e6 / static_cast<double>(config.rate_hz)));
  }
  auto processor = std::make_unique<firmware::EngineProcessor>();  // large: never on the stack
  if (processor->configure(model, config, lag_frames) != core::Status::kOk) {
    throw Error("sim: the engine rejected the model or configuration (lag " +
                std::to_string(lag_frames) + ", allowed 0.." +
                std::to_string(core::engine::kMaxLagFrames) + ")");
  }
  std::vector<std::uint64_t> numbers(input.frames.size());
  for (std::size_t f = 0; f < input.frames.size(); ++f) {
    numbers[f] = input.frames[f].frame_number;
    if (f > 0 && numbers[f] <= numbers[f - 1]) {
      throw Error("sim: input frame numbers must increase");
    }
  }

  hal::sim::VirtualClock clock(0);
  hal::sim::ReplaySource source(clock);
  std::vector<hal::sim::ReplaySource::Timed> timed;
  timed.reserve(input.frames.size());
  for (std::size_t f = 0; f < input.frames.size(); ++f) {
    const SimFrame& sf = input.frames[f];
    if (sf.dropped) {
      continue;
    }
    hal::sim::ReplaySource::Timed t;
    t.deliver_at_us = (f + 1) * period_us - period_us / 2;
    t.frame.frame_number = sf.frame_number;
    t.frame.stamp_us = sf.stamp_us;
    for (const core::Point& p : sf.points) {
      if (t.frame.points.push_back(p) != core::Status::kOk) {
        break;  // beyond kMaxPoints, as any source truncates
      }
    }
    timed.push_back(t);
  }
  source.load(std::move(timed));
  const std::size_t frames = input.frames.size();
  hal::sim::RecordingSink sink(frames + 1);
  hal::sim::RecordingStatusOutput leds(clock, frames + 16);
  hal::sim::CountingWatchdog watchdog;
  ObservedProcessor observed(*processor, numbers, on_output);
  firmware::LoopConfig lc;
  lc.period_us = period_us;
  auto loop = std::make_unique<firmware::Loop>(clock, source, sink, leds, watchdog, observed, lc);
  loop->run(frames + 1);

  LoopRunResult r;
  r.loop = loop->stats();
  r.outputs = sink.frames().size();
  auto out = std::make_unique<core::MarkerFrame>();
  while (processor->flush(*out)) {
    on_output(*out, observed.index_of(out->frame_number), *processor, 0.0);
    ++r.flushed;
    ++r.outputs;
  }
  if (r.loop.frames_dropped_backlog != 0 || r.loop.frames_out_of_order != 0 ||
      sink.dropped() != 0) {
    throw Error("sim: the loop dropped frames in virtual time (internal error)");
  }
  r.led_changes = leds.changes().size();
  r.watchdog_kicks = watchdog.kicks();
  return r;
}

void OutputLog::add(const core::MarkerFrame& out, std::size_t frame,
                    const firmware::EngineProcessor& proc, double step_us_now) {
  const std::size_t n = out.markers.size();
  std::vector<int> p(n);
  for (std::size_t m = 0; m < n; ++m) {
    p[m] = proc.engine().emitted_point(m);
    if (out.markers[m].state == core::MarkerState::kPredicted) {
      const auto src = static_cast<std::size_t>(proc.engine().engine().prediction_source(m));
      ++by_source[std::min(src, by_source.size() - 1)];
    }
  }
  if (trace) {
    const core::engine::Engine& e = proc.engine().engine();
    std::vector<core::Vec3f> pv(n);
    std::vector<float> gv(n);
    std::vector<std::uint8_t> sv(n);
    for (std::size_t m = 0; m < n; ++m) {
      pv[m] = e.has_prediction(m) ? e.predicted_mm(m)
                                  : core::Vec3f::Constant(std::numeric_limits<float>::quiet_NaN());
      gv[m] = e.gate_mm(m);
      sv[m] = static_cast<std::uint8_t>(e.prediction_source(m));
    }
    std::vector<std::uint8_t> fv(core::kMaxPoints);
    for (std::size_t q = 0; q < fv.size(); ++q) {
      fv[q] = static_cast<std::uint8_t>(e.point_fate(q));
    }
    pred.push_back(std::move(pv));
    gate.push_back(std::move(gv));
    pred_src.push_back(std::move(sv));
    fate.push_back(std::move(fv));
  }
  outputs.push_back(out);
  points.push_back(std::move(p));
  frame_index.push_back(frame);
  step_us.push_back(step_us_now);
}

void OutputLog::fill(SimResult& r) const {
  using Src = core::engine::PredictionSource;
  r.pred_rigid = by_source[static_cast<std::size_t>(Src::kRigid)];
  r.pred_neighbours = by_source[static_cast<std::size_t>(Src::kNeighbours)];
  r.pred_constraints = by_source[static_cast<std::size_t>(Src::kConstraints)];
  r.pred_own = by_source[static_cast<std::size_t>(Src::kOwnHistory)];
  if (step_us.empty()) {
    return;
  }
  std::vector<double> c = step_us;
  std::sort(c.begin(), c.end());
  double sum = 0.0;
  for (const double v : c) {
    sum += v;
  }
  r.step_mean_us = sum / static_cast<double>(c.size());
  r.step_p99_us = c[static_cast<std::size_t>(0.99 * static_cast<double>(c.size() - 1))];
  r.step_max_us = c.back();
}

}  // namespace host_sim::engine
