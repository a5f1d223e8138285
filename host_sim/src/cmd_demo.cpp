// `gapless demo`: the built-in default end to end. A synthetic six-marker arm (the study's
// markers) at 200 Hz; a model is learned from its first, fault-free seconds; the rest gets the
// default faults (occlusions up to 1 s, anonymised reappearances, ghosts, swaps, noise, dropped
// frames) and is streamed through the firmware loop over the simulated HAL (virtual clock,
// replay source, recording sink, recorded LEDs) into firmware::EngineProcessor, the processor
// gaplessd runs (engine/loop_run.hpp); the output is scored against the truth like `gapless sim`.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <memory>
#include <random>

#include "core/engine/engine.hpp"
#include "firmware/engine_processor.hpp"
#include "host_sim/commands.hpp"
#include "host_sim/engine/loop_run.hpp"
#include "host_sim/engine/model_io.hpp"
#include "host_sim/engine/sim.hpp"
#include "host_sim/error.hpp"
#include "host_sim/synthetic_arm.hpp"

namespace host_sim {
namespace {

int run_demo(double seconds, std::uint64_t seed, double learn_seconds) {
  SyntheticArmOptions opt;
  opt.seconds = seconds + learn_seconds;
  opt.seed = seed;
  const Recording all = make_synthetic_arm(opt);
  const auto learn_frames = static_cast<std::size_t>(learn_seconds * all.rate_hz);
  engine::LearnOptions lo;
  lo.last_frame = learn_frames;
  const core::engine::MarkerModel model = engine::learn_model(all, lo);
  const Recording truth = slice_frames(all, learn_frames);
  const std::vector<int> idx = engine::match_columns(truth, model);
  const engine::SimInput input =
      engine::inject_faults(truth, idx, engine::FaultProfile{}, seed + 17);
  const std::size_t frames = truth.frame_count();

  const auto period_us = static_cast<std::uint64_t>(1e6 / truth.rate_hz);
  core::engine::EngineConfig cfg;
  cfg.rate_hz = static_cast<float>(truth.rate_hz);
  // The box's path: replay source -> firmware::Loop (virtual clock) -> firmware::EngineProcessor
  // -> recording sink (engine/loop_run.hpp); per output, which input point each marker took.
  const std::size_t n = model.marker_count;
  engine::OutputLog log;
  log.outputs.reserve(frames);
  const engine::LoopRunResult run = engine::run_in_loop(
      model, cfg, 0, input,
      [&log](const core::MarkerFrame& out, std::size_t f, const firmware::EngineProcessor& proc,
             double step_us) { log.add(out, f, proc, step_us); },
      period_us);
  engine::SimResult r =
      engine::score_outputs(truth, idx, model, input, log.outputs, log.points, log.frame_index);
  log.fill(r);

  std::printf(
      "gapless demo: synthetic arm (%zu markers) at %.0f Hz, seed %llu; model learned from "
      "the first %.1f s (%zu clusters, %zu constraints); %zu frames with default faults\n",
      n, truth.rate_hz, static_cast<unsigned long long>(seed), learn_seconds, model.clusters.size(),
      model.constraints.size(), frames);
  std::printf(
      "pipeline: replay source -> firmware loop (virtual clock) -> firmware::EngineProcessor "
      "(core::engine::LaggedEngine, lag 0) -> recording sink\n\n");
  std::fputs(engine::summary_table(r).c_str(), stdout);
  const firmware::LoopStats& st = run.loop;
  std::printf(
      "\nloop: cycles %llu, frames in %llu, processed %llu, missing (dropped) %llu, missed "
      "deadlines %llu\n",
      static_cast<unsigned long long>(st.cycles), static_cast<unsigned long long>(st.frames_in),
      static_cast<unsigned long long>(st.frames_processed),
      static_cast<unsigned long long>(st.frames_missing),
      static_cast<unsigned long long>(st.missed_deadlines));
  std::printf("leds: %zu level changes, watchdog kicks %llu\n", run.led_changes,
              static_cast<unsigned long long>(run.watchdog_kicks));
  return run.outputs == frames - input.dropped_frames ? 0 : 1;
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
