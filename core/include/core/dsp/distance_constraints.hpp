// Neighbouring-marker distance constraints (the study's correction of a prediction): for each
// neighbour with expected distance (mean, std), if |prediction - neighbour| exceeds mean + margin
// (or falls below mean - margin), the prediction is moved along the neighbour-to-prediction
// direction to the expected (mean) distance. Passes over all neighbours repeat until a pass
// changes nothing, bounded by max_iterations (contradictory constraints never converge; the
// result then reports converged = false and the position after the last pass).
// Also: DistanceStats, a running mean/std of a pair distance, to learn the constraints.
// Callers: the real-time engine (predicted markers with known neighbours, identification checks),
// the accuracy program. Cost: O(iterations * neighbours), no heap, no exceptions. Units: mm.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/fixed_vector.hpp"
#include "core/types.hpp"

namespace core::dsp {

/// Neighbours per constrained marker.
inline constexpr std::size_t kMaxNeighbours = 16;

struct DistanceConstraint {
  Vec3f neighbour_mm = Vec3f::Zero();  // the neighbour's current (measured or predicted) position
  float mean_mm = 0.0F;                // expected distance
  float std_mm = 0.0F;                 // its standard deviation over the trial
};

using NeighbourList = FixedVector<DistanceConstraint, kMaxNeighbours>;

struct DistanceCorrectionParams {
  /// margin = margin_std * std (the study: 2).
  float margin_std = 2.0F;
  /// Also correct predictions closer than mean - margin (the study only names "exceeds").
  bool correct_too_close = true;
  /// Passes over all neighbours at most (>= 1).
  int max_iterations = 20;
};

struct DistanceCorrectionResult {
  Vec3f pos_mm = Vec3f::Zero();
  int iterations = 0;      // passes run (a final pass without change counts)
  int corrections = 0;     // single moves made
  bool converged = false;  // the last pass changed nothing
};

/// Corrects `predicted_mm` against the neighbours. A neighbour at the same position as the
/// prediction (no direction) is skipped; so are constraints with mean <= 0.
[[nodiscard]] DistanceCorrectionResult correct_distances(
    const Vec3f& predicted_mm, const NeighbourList& neighbours,
    const DistanceCorrectionParams& params = DistanceCorrectionParams{}) noexcept;

/// Whether a position satisfies every constraint within its margin (identification checks).
/// Returns the number of violated constraints.
[[nodiscard]] int count_violations(const Vec3f& pos_mm, const NeighbourList& neighbours,
                                   float margin_std = 2.0F) noexcept;

/// Running mean and standard deviation (Welford, double) of one pair distance.
class DistanceStats {
 public:
  void add(double distance_mm) noexcept;
  void clear() noexcept { *this = DistanceStats{}; }
  [[nodiscard]] std::uint32_t count() const noexcept { return n_; }
  [[nodiscard]] float mean_mm() const noexcept { return static_cast<float>(mean_); }
  /// Population standard deviation; 0 with fewer than 2 samples.
  [[nodiscard]] float std_mm() const noexcept;

 private:
  double mean_ = 0.0;
  double m2_ = 0.0;
  std::uint32_t n_ = 0;
};

}  // namespace core::dsp
