// EngineProcessor: the FrameProcessor that runs the model-based engine in the loop. It owns a
// core::engine::LaggedEngine (lag 0..core::engine::kMaxLagFrames frames): with lag N the marker
// frame for input frame t is produced when frame t+N has been processed, so the box's output is
// N frames late (N x the frame period) and may use input up to t+N to fill closed gaps. Lag 0 is
// the plain real-time engine. gaplessd builds one (static: ~0.8 MB) when its config names a
// model; `gapless sim` / `gapless demo` build one over the simulated HAL.
// Callers: gaplessd's main, host_sim (sim, demo), tests. Cost: one engine step per frame, no heap,
// no exceptions after configure(). Units: mm, frames, Hz.
#pragma once

#include "core/engine/lagged_engine.hpp"
#include "core/engine/marker_model.hpp"
#include "firmware/loop.hpp"

namespace firmware {

class EngineProcessor final : public FrameProcessor {
 public:
  /// Configure phase. kInvalidArgument for a bad model or config, or a lag outside 0..50.
  [[nodiscard]] core::Status configure(const core::engine::MarkerModel& model,
                                       const core::engine::EngineConfig& config,
                                       int lag_frames) noexcept;
  /// One input frame; true when `out` holds the frame `lag` frames back (always true at lag 0).
  bool process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override;
  /// After the last input (simulator runs; a live stream never ends): the frames still held,
  /// one per call; false when none is left.
  bool flush(core::MarkerFrame& out) noexcept;
  /// Forgets all tracks and held frames.
  void reset() noexcept;

  /// Introspection for scoring (emitted_point, engine().prediction_source, ...).
  [[nodiscard]] const core::engine::LaggedEngine& engine() const noexcept { return engine_; }
  [[nodiscard]] int lag_frames() const noexcept { return engine_.lag_frames(); }

 private:
  core::engine::LaggedEngine engine_;
};

}  // namespace firmware
