// Basic value types of the real-time path: input points and frames, output markers and frames.
// Callers: the engine, the HAL (sources fill PointFrame, sinks read MarkerFrame), the host tool.
// Units: positions in mm, times in µs, residuals in mm. Cost: plain structs, copied by value.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "core/fixed_vector.hpp"
#include "core/limits.hpp"

namespace core {

using Vec3f = Eigen::Matrix<float, 3, 1>;

/// One reconstructed 3D point as a capture system delivers it.
struct Point {
  Vec3f pos_mm = Vec3f::Zero();
  /// The capture system's own short-term id (trajectory id, NatNet id, QTM id, C3D column + 1);
  /// 0 when unknown. A strong hint for association, never trusted blindly.
  std::uint32_t source_id = 0;
  /// Reconstruction residual; negative when the source does not report one.
  float residual_mm = -1.0F;
};

/// One input frame: anonymous (or hinted) points at one capture instant.
struct PointFrame {
  std::uint64_t frame_number = 0;
  std::uint64_t stamp_us = 0;  // capture time
  FixedVector<Point, kMaxPoints> points;
};

/// What the engine knows about one marker in one output frame.
enum class MarkerState : std::uint8_t {
  kMissing = 0,       // no data and nothing trustworthy to fill with
  kMeasured = 1,      // position is a measured point (possibly smoothed)
  kPredicted = 2,     // extrapolated while hidden (real time)
  kBlended = 3,       // moving from prediction back to the data after reappearance
  kInterpolated = 4,  // filled from both ends (only with output lag or offline)
};

/// Stable lower-case name ("missing", "measured", ...). Never null.
[[nodiscard]] const char* to_string(MarkerState s) noexcept;

/// Whether the state carries a usable position.
[[nodiscard]] constexpr bool has_position(MarkerState s) noexcept {
  return s != MarkerState::kMissing;
}

/// Summary for the status LEDs and the stats message.
enum class Health : std::uint8_t {
  kAllMeasured = 0,
  kSomePredicted = 1,
  kDegraded = 2,  // many markers filled, or fills of low confidence
  kLost = 3,      // nothing is tracked
};

[[nodiscard]] const char* to_string(Health h) noexcept;

struct MarkerSample {
  Vec3f pos_mm = Vec3f::Zero();
  MarkerState state = MarkerState::kMissing;
  /// Expected position error (1 sigma); 0 for raw measurements of unknown quality.
  float expected_error_mm = 0.0F;
};

/// Per-frame counters the engine reports alongside the markers.
struct FrameCounters {
  std::uint16_t ghosts_rejected = 0;
  std::uint16_t unassigned_points = 0;
  std::uint16_t new_tracks = 0;
  std::uint16_t swaps_repaired = 0;
  std::uint16_t relabels = 0;
  std::uint16_t points_dropped = 0;  // beyond kMaxPoints
};

/// One output frame: one sample per model marker, in model order.
struct MarkerFrame {
  std::uint64_t frame_number = 0;
  std::uint64_t stamp_us = 0;
  FixedVector<MarkerSample, kMaxMarkers> markers;
  FrameCounters counters;
  Health health = Health::kLost;
};

/// Health of a frame from its marker states alone: all measured, some predicted, degraded when
/// at least `degraded_share` of the markers are filled or missing, lost when none is measured.
[[nodiscard]] Health summarize_health(const MarkerFrame& frame, float degraded_share) noexcept;

}  // namespace core
