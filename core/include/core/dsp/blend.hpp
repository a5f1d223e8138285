// ReappearanceBlend: the study's real-time rule for a marker that reappears after a gap, so the
// output does not jump from the prediction to the data. Over n frames (default 10):
//   output_1 = predicted + (1/n) (data_1 - predicted)        (predicted = the previous prediction)
//   output_i = output_{i-1} + (i/n) (data_i - output_{i-1}),  2 <= i <= n   (output_n = data_n)
// After n outputs the blend is finished and outputs are the data.
// Callers: the real-time engine (per marker, state Blended). Cost: O(1) per frame, no heap.
// Units: mm.
#pragma once

#include "core/status.hpp"
#include "core/types.hpp"

namespace core::dsp {

/// Longest blend accepted (frames).
inline constexpr int kMaxBlendFrames = 1000;

class ReappearanceBlend {
 public:
  /// n_frames in 1..kMaxBlendFrames (1 = jump to the data at once); kInvalidArgument otherwise.
  [[nodiscard]] Status configure(int n_frames = 10) noexcept;
  [[nodiscard]] int n_frames() const noexcept { return n_; }

  /// Starts a blend from the previous predicted position (the engine's prediction for the
  /// marker). The next step() gives output_1.
  void start(const Vec3f& predicted_mm) noexcept;
  /// Output for this frame's data; the data itself when no blend is active.
  [[nodiscard]] Vec3f step(const Vec3f& data_mm) noexcept;
  /// A blend is running (fewer than n outputs given since start()).
  [[nodiscard]] bool active() const noexcept { return active_; }
  /// Outputs given since start() (0..n).
  [[nodiscard]] int steps_done() const noexcept { return i_; }
  /// Drops the blend (e.g. the track was lost again); outputs become the data.
  void cancel() noexcept { active_ = false; }
  /// The last output (or the start position before the first step).
  [[nodiscard]] const Vec3f& last_output_mm() const noexcept { return prev_mm_; }

 private:
  Vec3f prev_mm_ = Vec3f::Zero();
  int n_ = 10;
  int i_ = 0;
  bool active_ = false;
};

}  // namespace core::dsp
