// `gapless demo`: the built-in default end to end. A synthetic six-marker arm at 200 Hz with
// occlusion gaps is streamed through the firmware loop over the simulated HAL (virtual clock,
// replay source, recording sink, recorded LEDs) and the result is scored against the truth.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <random>

#include "core/source_id_labeler.hpp"
#include "firmware/loop.hpp"
#include "hal/sim/recording_sink.hpp"
#include "hal/sim/replay_source.hpp"
#include "hal/sim/virtual_clock.hpp"
#include "host_sim/commands.hpp"
#include "host_sim/synthetic_arm.hpp"

namespace host_sim {
namespace {

class LabelerProcessor final : public firmware::FrameProcessor {
 public:
  explicit LabelerProcessor(core::SourceIdLabeler& l) : labeler_(l) {}
  void process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
    labeler_.step(in, out);
  }

 private:
  core::SourceIdLabeler& labeler_;
};

int run_demo(double seconds, std::uint64_t seed) {
  SyntheticArmOptions opt;
  opt.seconds = seconds;
  opt.seed = seed;
  Recording truth = make_synthetic_arm(opt);
  const std::size_t frames = truth.frame_count();
  const std::size_t markers = truth.marker_count();

  // Occlusions: each marker hidden in a few random runs of 5..60 frames.
  std::mt19937_64 rng(seed + 17);
  std::vector<std::uint8_t> hidden(frames * markers, 0);
  std::uniform_int_distribution<std::size_t> start(0, frames > 60 ? frames - 61 : 0);
  std::uniform_int_distribution<std::size_t> len(5, 60);
  for (std::size_t m = 0; m < markers; ++m) {
    for (int k = 0; k < 4; ++k) {
      const std::size_t s = start(rng);
      const std::size_t l = len(rng);
      for (std::size_t f = s; f < s + l && f < frames; ++f) {
        hidden[f * markers + m] = 1;
      }
    }
  }

  const auto period_us = static_cast<std::uint64_t>(1e6 / truth.rate_hz);
  hal::sim::VirtualClock clock(0);
  hal::sim::ReplaySource source(clock);
  std::vector<hal::sim::ReplaySource::Timed> timed(frames);
  for (std::size_t f = 0; f < frames; ++f) {
    timed[f].deliver_at_us = (f + 1) * period_us - period_us / 2;
    timed[f].frame.frame_number = f + 1;
    timed[f].frame.stamp_us = f * period_us;
    for (std::size_t m = 0; m < markers; ++m) {
      if (hidden[f * markers + m] != 0) {
        continue;
      }
      core::Point p;
      p.pos_mm = truth.pos(f, m);
      p.source_id = static_cast<std::uint32_t>(m + 1);
      (void)timed[f].frame.points.push_back(p);
    }
  }
  source.load(std::move(timed));
  hal::sim::RecordingSink sink(frames);
  hal::sim::RecordingStatusOutput leds(clock, frames + 16);
  hal::sim::CountingWatchdog watchdog;
  core::SourceIdLabeler labeler;
  (void)labeler.configure(markers);
  LabelerProcessor processor(labeler);
  firmware::LoopConfig cfg;
  cfg.period_us = period_us;
  firmware::Loop loop(clock, source, sink, leds, watchdog, processor, cfg);
  loop.run(frames + 1);

  std::printf("gapless demo: synthetic arm, %zu markers, %zu frames at %.0f Hz, seed %llu\n",
              markers, frames, truth.rate_hz, static_cast<unsigned long long>(seed));
  std::printf("pipeline: replay source -> firmware loop (virtual clock) -> source-id labeler\n\n");
  std::printf("%-6s %10s %10s %12s\n", "marker", "measured", "missing", "max err mm");
  for (std::size_t m = 0; m < markers; ++m) {
    std::size_t measured = 0;
    std::size_t missing = 0;
    double max_err = 0.0;
    for (const core::MarkerFrame& out : sink.frames()) {
      const std::size_t f = out.frame_number - 1;
      const core::MarkerSample& s = out.markers[m];
      if (s.state == core::MarkerState::kMeasured) {
        ++measured;
        max_err = std::max(max_err, static_cast<double>((s.pos_mm - truth.pos(f, m)).norm()));
      } else {
        ++missing;
      }
    }
    std::printf("%-6s %10zu %10zu %12.3f\n", truth.names[m].c_str(), measured, missing, max_err);
  }
  const firmware::LoopStats& st = loop.stats();
  std::printf(
      "\nloop: cycles %llu, frames in %llu, processed %llu, missed deadlines %llu, overruns %llu\n",
      static_cast<unsigned long long>(st.cycles), static_cast<unsigned long long>(st.frames_in),
      static_cast<unsigned long long>(st.frames_processed),
      static_cast<unsigned long long>(st.missed_deadlines),
      static_cast<unsigned long long>(st.overruns));
  std::printf("leds: %zu level changes, watchdog kicks %llu\n", leds.changes().size(),
              static_cast<unsigned long long>(watchdog.kicks()));
  return sink.frames().size() == frames ? 0 : 1;
}

}  // namespace

void add_demo_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("demo", "Run the built-in synthetic capture end to end");
  auto seconds = std::make_shared<double>(10.0);
  auto seed = std::make_shared<std::uint64_t>(1);
  cmd->add_option("--seconds", *seconds, "Length of the synthetic capture")
      ->check(CLI::Range(0.5, 600.0));
  cmd->add_option("--seed", *seed, "Random seed for noise and faults");
  cmd->callback([&exit_code, seconds, seed] { exit_code = run_demo(*seconds, *seed); });
}

}  // namespace host_sim
