// `gapless demo`: the built-in default end to end. A synthetic six-marker arm (the study's
// markers) at 200 Hz; a model is learned from its first, fault-free seconds; the rest gets the
// default faults (occlusions up to 1 s, anonymised reappearances, ghosts, swaps, noise, dropped
// frames) and is streamed through the firmware loop over the simulated HAL (virtual clock,
// replay source, recording sink, recorded LEDs) into the real-time engine; the output is scored
// against the truth like `gapless sim` does.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <random>

#include "core/engine/engine.hpp"
#include "firmware/loop.hpp"
#include "hal/sim/recording_sink.hpp"
#include "hal/sim/replay_source.hpp"
#include "hal/sim/virtual_clock.hpp"
#include "host_sim/commands.hpp"
#include "host_sim/engine/model_io.hpp"
#include "host_sim/engine/sim.hpp"
#include "host_sim/error.hpp"
#include "host_sim/synthetic_arm.hpp"

namespace host_sim {
namespace {

// Runs the engine in the loop and keeps, per processed frame, which input point each marker
// took (for scoring; the vector is reserved in the configure phase).
class EngineProcessor final : public firmware::FrameProcessor {
 public:
  EngineProcessor(core::engine::Engine& e, std::size_t frames) : engine_(e) {
    points_.reserve(frames * e.marker_count());
    numbers_.reserve(frames);
  }
  void process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
    engine_.step(in, out);
    if (numbers_.size() < numbers_.capacity()) {
      numbers_.push_back(in.frame_number);
      for (std::size_t m = 0; m < engine_.marker_count(); ++m) {
        points_.push_back(engine_.assigned_point(m));
      }
    }
  }
  [[nodiscard]] const std::vector<int>& points() const noexcept { return points_; }
  [[nodiscard]] const std::vector<std::uint64_t>& numbers() const noexcept { return numbers_; }

 private:
  core::engine::Engine& engine_;
  std::vector<int> points_;
  std::vector<std::uint64_t> numbers_;
};

Recording tail(const Recording& r, std::size_t from) {
  Recording s = r;
  s.resize(r.frame_count() - from, r.marker_count());
  s.names = r.names;
  for (std::size_t f = from; f < r.frame_count(); ++f) {
    for (std::size_t m = 0; m < r.marker_count(); ++m) {
      s.set(f - from, m, r.pos(f, m), r.state(f, m));
    }
  }
  return s;
}

int run_demo(double seconds, std::uint64_t seed, double learn_seconds) {
  SyntheticArmOptions opt;
  opt.seconds = seconds + learn_seconds;
  opt.seed = seed;
  const Recording all = make_synthetic_arm(opt);
  const auto learn_frames = static_cast<std::size_t>(learn_seconds * all.rate_hz);
  engine::LearnOptions lo;
  lo.last_frame = learn_frames;
  const core::engine::MarkerModel model = engine::learn_model(all, lo);
  const Recording truth = tail(all, learn_frames);
  const std::vector<int> idx = engine::match_columns(truth, model);
  const engine::SimInput input =
      engine::inject_faults(truth, idx, engine::FaultProfile{}, seed + 17);
  const std::size_t frames = truth.frame_count();

  const auto period_us = static_cast<std::uint64_t>(1e6 / truth.rate_hz);
  hal::sim::VirtualClock clock(0);
  hal::sim::ReplaySource source(clock);
  std::vector<hal::sim::ReplaySource::Timed> timed;
  timed.reserve(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    const engine::SimFrame& sf = input.frames[f];
    if (sf.dropped) {
      continue;
    }
    hal::sim::ReplaySource::Timed t;
    t.deliver_at_us = (f + 1) * period_us - period_us / 2;
    t.frame.frame_number = sf.frame_number;
    t.frame.stamp_us = sf.stamp_us;
    for (const core::Point& p : sf.points) {
      (void)t.frame.points.push_back(p);
    }
    timed.push_back(t);
  }
  source.load(std::move(timed));
  hal::sim::RecordingSink sink(frames);
  hal::sim::RecordingStatusOutput leds(clock, frames + 16);
  hal::sim::CountingWatchdog watchdog;
  auto eng = std::make_unique<core::engine::Engine>();
  core::engine::EngineConfig cfg;
  cfg.rate_hz = static_cast<float>(truth.rate_hz);
  if (eng->configure(model, cfg) != core::Status::kOk) {
    throw Error("demo: the engine rejected the learned model");
  }
  EngineProcessor processor(*eng, frames);
  firmware::LoopConfig lcfg;
  lcfg.period_us = period_us;
  firmware::Loop loop(clock, source, sink, leds, watchdog, processor, lcfg);
  loop.run(frames + 1);

  // Score: outputs in processing order, matched to the input frames by frame number.
  std::vector<core::MarkerFrame> outs(sink.frames().begin(), sink.frames().end());
  std::vector<std::vector<int>> pts;
  std::vector<std::size_t> fidx;
  const std::size_t n = model.marker_count;
  for (std::size_t k = 0; k < processor.numbers().size(); ++k) {
    fidx.push_back(static_cast<std::size_t>(processor.numbers()[k] - 1));
    pts.emplace_back(processor.points().begin() + static_cast<std::ptrdiff_t>(k * n),
                     processor.points().begin() + static_cast<std::ptrdiff_t>((k + 1) * n));
  }
  outs.resize(std::min(outs.size(), fidx.size()));
  fidx.resize(outs.size());
  pts.resize(outs.size());
  const engine::SimResult r = engine::score_outputs(truth, idx, model, input, outs, pts, fidx);

  std::printf(
      "gapless demo: synthetic arm (%zu markers) at %.0f Hz, seed %llu; model learned from "
      "the first %.1f s (%zu clusters, %zu constraints); %zu frames with default faults\n",
      n, truth.rate_hz, static_cast<unsigned long long>(seed), learn_seconds, model.clusters.size(),
      model.constraints.size(), frames);
  std::printf(
      "pipeline: replay source -> firmware loop (virtual clock) -> core::engine::Engine\n\n");
  std::fputs(engine::summary_table(r).c_str(), stdout);
  const firmware::LoopStats& st = loop.stats();
  std::printf(
      "\nloop: cycles %llu, frames in %llu, processed %llu, missing (dropped) %llu, missed "
      "deadlines %llu\n",
      static_cast<unsigned long long>(st.cycles), static_cast<unsigned long long>(st.frames_in),
      static_cast<unsigned long long>(st.frames_processed),
      static_cast<unsigned long long>(st.frames_missing),
      static_cast<unsigned long long>(st.missed_deadlines));
  std::printf("leds: %zu level changes, watchdog kicks %llu\n", leds.changes().size(),
              static_cast<unsigned long long>(watchdog.kicks()));
  return sink.frames().size() == frames - input.dropped_frames ? 0 : 1;
}

}  // namespace

void add_demo_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("demo", "Run the built-in synthetic capture end to end");
  auto seconds = std::make_shared<double>(10.0);
  auto seed = std::make_shared<std::uint64_t>(1);
  auto learn = std::make_shared<double>(3.0);
  cmd->add_option("--seconds", *seconds, "Length of the faulty part of the synthetic capture")
      ->check(CLI::Range(0.5, 600.0));
  cmd->add_option("--seed", *seed, "Random seed for noise and faults");
  cmd->add_option("--learn-seconds", *learn, "Fault-free seconds the model is learned from")
      ->check(CLI::Range(0.5, 60.0));
  cmd->callback(
      [&exit_code, seconds, seed, learn] { exit_code = run_demo(*seconds, *seed, *learn); });
}

}  // namespace host_sim
