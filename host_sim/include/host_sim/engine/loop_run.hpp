// Runs a simulator input through the real firmware loop over the simulated HAL, as on the box:
// replay source (frame f delivered half a period before cycle f's deadline, dropped frames never
// delivered) -> firmware::Loop (virtual clock, one frame per cycle) -> firmware::EngineProcessor
// (LaggedEngine, lag 0..50) -> recording sink, with recorded LEDs and a counting watchdog. After
// the input the frames a lag still holds are flushed (a live stream never ends; a file does).
// `on_output` sees every output frame while the engine's introspection (emitted points,
// prediction sources) still belongs to it, so scoring can read it.
// Callers: `gapless sim` (run_sim), `gapless demo`, tests. May allocate; throws host_sim::Error.
// Cost: one loop cycle per input frame. Units: µs (virtual time, step wall time), frames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/engine/engine.hpp"
#include "core/engine/marker_model.hpp"
#include "firmware/engine_processor.hpp"
#include "firmware/loop.hpp"
#include "host_sim/engine/sim.hpp"

namespace host_sim::engine {

/// Called for each output frame in output order: `input_index` = index into SimInput::frames of
/// the frame it belongs to; `step_us` = wall time of the processor call that produced it (0 for
/// frames flushed after the input ended).
using LoopOutputFn =
    std::function<void(const core::MarkerFrame& out, std::size_t input_index,
                       const firmware::EngineProcessor& processor, double step_us)>;

struct LoopRunResult {
  firmware::LoopStats loop;
  std::size_t outputs = 0;      // frames published by the loop + flushed
  std::size_t flushed = 0;      // of those, flushed after the input ended
  std::size_t led_changes = 0;  // recorded status-output level changes
  std::uint64_t watchdog_kicks = 0;
};

/// period_us 0 = from config.rate_hz.
LoopRunResult run_in_loop(const core::engine::MarkerModel& model,
                          const core::engine::EngineConfig& config, int lag_frames,
                          const SimInput& input, const LoopOutputFn& on_output,
                          std::uint64_t period_us = 0);

/// The outputs of one run as the scoring wants them (run_sim, the demo): per output, the input
/// point each marker took and its input frame index; plus the source of every predicted
/// sample and the step times, which `fill` copies into a SimResult.
struct OutputLog {
  std::vector<core::MarkerFrame> outputs;
  std::vector<std::vector<int>> points;
  std::vector<std::size_t> frame_index;
  std::vector<double> step_us;
  std::array<std::size_t, 5> by_source{};  // indexed by core::engine::PredictionSource
  // Developer diagnostics (GAPLESS_SIM_TRACE): per frame, per marker the engine's prediction
  // (NaN when none), gate and source; per point its fate.
  bool trace = false;
  std::vector<std::vector<core::Vec3f>> pred;
  std::vector<std::vector<float>> gate;
  std::vector<std::vector<std::uint8_t>> pred_src;
  std::vector<std::vector<std::uint8_t>> fate;

  /// Use as (or from) the run_in_loop callback.
  void add(const core::MarkerFrame& out, std::size_t frame, const firmware::EngineProcessor& proc,
           double step_us_now);
  /// Prediction sources and step time statistics (mean, p99, max) into `r`.
  void fill(SimResult& r) const;
};

}  // namespace host_sim::engine
