// Extrapolation of a hidden marker from its own history (real time, while it is missing):
//  - AverageVelocityPredictor: the study's method. Velocity = mean of the per-frame differences
//    over the last n frames (n = 12 by default, the study's best without smoothing); optionally
//    the recent history is first smoothed by the whole-segment RTS (rts.hpp) and the newest
//    smoothed position becomes the anchor. predict(k) = anchor + k * velocity.
//  - Kalman prediction: Kalman3::predict_ahead(k, &std) (kalman.hpp), with growing expected error.
//  - polynomial_extrapolate(): least-squares polynomial fit of the history, a reference only
//    (the study found it unreliable).
// Callers: the real-time engine (per marker), the accuracy program. Cost: push O(1); freeze()
// O(n) unsmoothed, O(smooth_frames) with smoothing; predict O(1). No heap, no exceptions.
// Units: positions mm; velocities here are mm per frame (the history is frame-spaced).
#pragma once

#include <array>
#include <cstdint>

#include "core/dsp/kalman.hpp"
#include "core/dsp/rts.hpp"
#include "core/status.hpp"
#include "core/types.hpp"

namespace core::dsp {

/// History capacity of the predictor (frames).
inline constexpr int kMaxPredictorHistory = 64;

struct AverageVelocityParams {
  /// Number of per-frame differences averaged (1..63); needs n+1 positions of history.
  int n_diffs = 12;
  /// Smooth the last smooth_frames positions by whole-segment RTS before taking velocity.
  bool smooth = false;
  /// Frames of history smoothed (order+2 .. 64); the study used 50.
  int smooth_frames = 50;
  /// Model for the smoothing (dt_s must be the frame period).
  KalmanParams smoother{};
};

class AverageVelocityPredictor {
 public:
  /// kInvalidArgument for out-of-range parameters (nothing changes). Clears the history.
  [[nodiscard]] Status configure(const AverageVelocityParams& p) noexcept;
  [[nodiscard]] const AverageVelocityParams& params() const noexcept { return params_; }

  /// Empties the history and the frozen prediction.
  void reset() noexcept;
  /// Appends the position of the next consecutive frame (measured, blended or filled). A frame
  /// without any position breaks the history: call reset() then.
  void push(const Vec3f& pos_mm) noexcept;
  /// Positions held (0..64).
  [[nodiscard]] int size() const noexcept { return count_; }
  /// Position `age` frames back (0 = newest), age < size().
  [[nodiscard]] const Vec3f& history(int age) const noexcept;

  /// Computes anchor and velocity from the current history (call at the first missing frame).
  /// With fewer than n_diffs+1 positions, the available differences are averaged; with one
  /// position the velocity is zero; kNoData with none. With smoothing, `scratch` must hold
  /// rts_scratch_doubles(smooth_frames) doubles (kTooLarge otherwise); it is not kept.
  [[nodiscard]] Status freeze(RtsScratch scratch = RtsScratch{}) noexcept;
  [[nodiscard]] bool frozen() const noexcept { return frozen_; }
  /// Frozen anchor + k * velocity: position k frames after the newest history frame.
  [[nodiscard]] Vec3f predict(int k_frames_ahead) const noexcept;
  [[nodiscard]] const Vec3f& anchor_mm() const noexcept { return anchor_mm_; }
  [[nodiscard]] const Vec3f& velocity_mm_per_frame() const noexcept { return vel_mm_per_frame_; }

 private:
  AverageVelocityParams params_{};
  std::array<Vec3f, kMaxPredictorHistory> ring_{};
  int head_ = -1;
  int count_ = 0;
  Vec3f anchor_mm_ = Vec3f::Zero();
  Vec3f vel_mm_per_frame_ = Vec3f::Zero();
  bool frozen_ = false;
};

/// Mean of the last n per-frame differences of positions[0..count) (oldest first):
/// (p[count-1] - p[count-1-n]) / n, n clamped to count-1. Zero when count < 2.
[[nodiscard]] Vec3f average_velocity_mm_per_frame(const Vec3f* positions_oldest_first, int count,
                                                  int n_diffs) noexcept;

/// Reference method: least-squares polynomial of `degree` (0..3) through the last `fit_frames`
/// positions (oldest first, fit_frames <= count, >= degree+1), evaluated k frames after the
/// newest. kInvalidArgument for bad arguments, kNoData when the fit is singular.
[[nodiscard]] Status polynomial_extrapolate(const Vec3f* positions_oldest_first, int count,
                                            int fit_frames, int degree, int k_frames_ahead,
                                            Vec3f* out_mm) noexcept;

}  // namespace core::dsp
