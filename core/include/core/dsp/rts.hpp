// Rauch-Tung-Striebel smoothers on the Kalman3 model (kalman.hpp):
//  - FixedLagRts<Window>: real time. Runs the filter and keeps the last Window filter states in a
//    ring; gives the smoothed estimate of frame (newest - lag) using everything up to the newest.
//  - rts_smooth_segment(): offline, a whole segment on caller buffers, missing frames allowed.
// Callers: the real-time engine (smoothed history before a gap, smoothed output with a lag),
// the average-velocity predictor (smoothed history), `gapless filter --kalman`, accuracy tools.
// Cost: FixedLagRts::step O(lag) small fixed products (the RTS gains depend only on covariances
// and are computed once per frame); rts_smooth_segment O(n). No heap, no exceptions.
// Units: mm, mm/s, s (as kalman.hpp). Smoothed estimates equal the batch MAP (least-squares)
// solution of the same model on the same window (tests/core/dsp_estimation).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/dsp/kalman.hpp"
#include "core/status.hpp"
#include "core/types.hpp"

namespace core::dsp {

/// Largest FixedLagRts window (frames).
inline constexpr int kMaxRtsWindow = 64;

namespace detail {
/// One frame of the fixed-lag ring: filtered state/covariance, predicted covariance of this
/// frame, and the RTS gain that links this frame to the next (valid once the next exists).
struct RtsSlot {
  KalmanState xf = KalmanState::Zero();
  KalmanState xp = KalmanState::Zero();
  KalmanMatrix Pf = KalmanMatrix::Zero();
  KalmanMatrix Pp = KalmanMatrix::Zero();
  KalmanMatrix C = KalmanMatrix::Zero();
  bool measured = false;
};

/// Shared implementation of FixedLagRts over a ring of `capacity` slots.
struct FixedLagCore {
  Kalman3 filter;
  int capacity = 0;
  int head = -1;  // slot of the newest frame
  int count = 0;  // frames held (<= capacity)

  [[nodiscard]] Status configure(const KalmanParams& p, int cap) noexcept;
  void reset(RtsSlot* ring, const Vec3f& pos_mm) noexcept;
  void step(RtsSlot* ring, const Vec3f* z_mm) noexcept;  // z null = missing
  [[nodiscard]] Status smoothed(const RtsSlot* ring, int lag, Vec3f* pos_mm, Vec3f* vel_mm_per_s,
                                float* std_mm) const noexcept;
};
}  // namespace detail

/// Fixed-lag RTS smoother over the last Window frames (2 <= Window <= 64).
template <int Window>
class FixedLagRts {
  static_assert(Window >= 2 && Window <= kMaxRtsWindow, "FixedLagRts window must be 2..64");

 public:
  /// kInvalidArgument for bad Kalman parameters.
  [[nodiscard]] Status configure(const KalmanParams& p) noexcept {
    return core_.configure(p, Window);
  }
  [[nodiscard]] bool ready() const noexcept { return core_.filter.ready(); }

  /// Starts a new track at the current frame with this measurement (empties the ring).
  void reset(const Vec3f& pos_mm) noexcept { core_.reset(ring_.data(), pos_mm); }
  /// Next frame with a measurement / without one. Before the first reset() step() resets.
  void step(const Vec3f& z_mm) noexcept { core_.step(ring_.data(), &z_mm); }
  void step_missing() noexcept { core_.step(ring_.data(), nullptr); }

  /// Frames in the ring (1..Window after a reset; 0 before).
  [[nodiscard]] int frames() const noexcept { return core_.count; }
  static constexpr int window() noexcept { return Window; }

  /// Smoothed estimate of frame (newest - lag), 0 <= lag < frames(); lag 0 = the filter
  /// estimate. Any output pointer may be null. kInvalidArgument when lag is out of range.
  [[nodiscard]] Status smoothed(int lag, Vec3f* pos_mm, Vec3f* vel_mm_per_s = nullptr,
                                float* std_mm = nullptr) const noexcept {
    return core_.smoothed(ring_.data(), lag, pos_mm, vel_mm_per_s, std_mm);
  }
  /// Smoothed position at a lag, clamped to the available frames; zero before the first reset.
  [[nodiscard]] Vec3f smoothed_mm(int lag) const noexcept {
    Vec3f p = Vec3f::Zero();
    const int l = lag < core_.count ? lag : core_.count - 1;
    if (l >= 0) {
      (void)core_.smoothed(ring_.data(), l, &p, nullptr, nullptr);
    }
    return p;
  }
  /// The underlying filter (newest estimate, prediction ahead).
  [[nodiscard]] const Kalman3& filter() const noexcept { return core_.filter; }

 private:
  detail::FixedLagCore core_{};
  std::array<detail::RtsSlot, Window> ring_{};
};

/// Scratch doubles rts_smooth_segment needs for n frames.
[[nodiscard]] constexpr std::size_t rts_scratch_doubles(std::size_t n_frames) noexcept {
  return n_frames * 56U;  // xf, xp (4x3 each), Pf, Pp (4x4 each)
}

/// A caller-owned scratch buffer (view).
struct RtsScratch {
  double* data = nullptr;
  std::size_t doubles = 0;
};

/// Inline storage for up to kFrames frames (e.g. a member of the predictor's owner).
template <std::size_t kFrames>
struct RtsScratchStorage {
  std::array<double, rts_scratch_doubles(kFrames)> buf{};
  [[nodiscard]] RtsScratch view() noexcept { return RtsScratch{buf.data(), buf.size()}; }
};

/// Whole-segment RTS smoothing of one marker.
///   z_mm:   n frames x 3 floats (x, y, z per frame), values of invalid frames ignored
///   valid:  n flags (nonzero = measured); null = all valid
///   out_mm: n x 3 smoothed positions (may alias z_mm)
///   out_vel_mm_per_s, out_std_mm: optional (n x 3 velocities, n position std), may be null
/// The prior (KalmanParams) sits at the first valid frame, as Kalman3::reset() there; frames
/// before it are back-extrapolated from the smoothed state of the first valid frame, frames after
/// the last valid one are the smoothed prediction. kNoData when no frame is valid (outputs
/// untouched), kTooLarge when scratch.doubles < rts_scratch_doubles(n), kInvalidArgument for bad
/// parameters or null buffers.
[[nodiscard]] Status rts_smooth_segment(const KalmanParams& params, const float* z_mm,
                                        const std::uint8_t* valid, std::size_t n, float* out_mm,
                                        float* out_vel_mm_per_s, float* out_std_mm,
                                        RtsScratch scratch) noexcept;

}  // namespace core::dsp
