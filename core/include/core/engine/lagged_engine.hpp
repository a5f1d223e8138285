// LaggedEngine: the engine with a configurable output lag of N frames (0..kMaxLagFrames). The
// output for frame t is emitted after frame t+N was processed, so it may use input up to t+N:
// a gap that closes within the window is filled from both ends (state interpolated): the
// engine's per-frame predictions (rigid fit / constraints / own history) are corrected by the
// error they had at the reappearance, growing linearly over the gap (zero at the last
// measurement); frames without any prediction are interpolated linearly between the two
// measurements. The reappearance blend is then unnecessary and the data is output directly.
// Lag 0 = the engine itself (pure real time).
// Callers: host_sim (clean, sim), firmware when a lag is configured, tests.
// Cost: engine step + O(M x N) for the closed gaps of this frame; no heap, no exceptions.
// Large object (~0.8 MB): static or allocated once in the configure phase. Units: mm, frames.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/engine/engine.hpp"

namespace core::engine {

inline constexpr int kMaxLagFrames = 50;

class LaggedEngine {
 public:
  /// kInvalidArgument for a bad model/config or a lag outside 0..kMaxLagFrames.
  [[nodiscard]] Status configure(const MarkerModel& model, const EngineConfig& config,
                                 int lag_frames) noexcept;
  void reset() noexcept;
  /// Feeds one frame; true when an output frame (the one `lag` frames back) was written.
  bool step(const PointFrame& in, MarkerFrame& out) noexcept;
  /// After the last input: emits the frames still held, one per call; false when empty.
  bool flush(MarkerFrame& out) noexcept;

  [[nodiscard]] int lag_frames() const noexcept { return lag_; }
  [[nodiscard]] const Engine& engine() const noexcept { return engine_; }
  /// Input point each marker was measured from in the frame last emitted (-1 none).
  [[nodiscard]] int emitted_point(std::size_t m) const noexcept { return emitted_points_[m]; }

 private:
  void close_gaps(std::size_t slot) noexcept;
  void emit(MarkerFrame& out) noexcept;
  [[nodiscard]] std::size_t slot_back(std::size_t k) const noexcept {
    return (head_ + kSlots - k) % kSlots;
  }

  static constexpr std::size_t kSlots = static_cast<std::size_t>(kMaxLagFrames) + 2;
  Engine engine_;
  int lag_ = 0;
  std::array<MarkerFrame, kSlots> ring_{};
  std::array<std::array<std::int16_t, kMaxMarkers>, kSlots> points_{};
  std::array<std::int16_t, kMaxMarkers> emitted_points_{};
  std::array<std::uint8_t, kMaxMarkers> skip_blend_{};
  std::size_t head_ = 0;   // slot of the newest frame
  std::size_t count_ = 0;  // frames held
};

}  // namespace core::engine
