// Rigid cluster fit: the best-fit rotation + translation (Kabsch / Horn, least squares, SVD with
// reflection fix) that maps a cluster's reference layout onto its visible markers, its RMS
// residual, and the prediction of hidden members from the reference layout. A marker on a rigid
// segment with three or more visible neighbours is predicted far better this way than from its
// own history.
// Callers: the real-time engine (hidden members of clusters, swap checks by residual), the
// accuracy program, post-processing fills. Cost: O(members) + one fixed 3x3 SVD (double); no
// heap, no exceptions. Units: mm.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "core/fixed_vector.hpp"
#include "core/types.hpp"

namespace core::dsp {

/// Members per cluster (visible_mask has one bit per member).
inline constexpr std::size_t kMaxClusterMembers = 16;

using ClusterPoints = FixedVector<Vec3f, kMaxClusterMembers>;

enum class RigidFitStatus : std::uint8_t {
  kOk = 0,
  kTooFewPoints,  // fewer than 3 visible members (or sizes differ / exceed capacity)
  kDegenerate,    // visible reference members (nearly) collinear: rotation about the line free
};

[[nodiscard]] const char* to_string(RigidFitStatus s) noexcept;

/// observed = rotation * reference + translation_mm.
struct RigidTransform {
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();
  Vec3f translation_mm = Vec3f::Zero();
  [[nodiscard]] Vec3f apply(const Vec3f& reference_mm) const noexcept {
    return rotation * reference_mm + translation_mm;
  }
};

struct RigidFitParams {
  /// The visible reference members count as collinear when the second-largest principal
  /// spread (RMS distance from their best line) is below this (mm).
  float min_spread_mm = 1.0F;
};

struct RigidFitResult {
  RigidTransform transform{};
  float rms_residual_mm = 0.0F;  // over the visible members used
  float max_residual_mm = 0.0F;
  int used = 0;                   // visible members used
  bool reflection_fixed = false;  // the SVD's best orthogonal map was a reflection, corrected
  RigidFitStatus status = RigidFitStatus::kTooFewPoints;
};

/// Fits reference_mm[i] -> observed_mm[i] over members i with bit i set in visible_mask (the
/// observed value of hidden members is ignored). Sizes must match. transform is identity unless
/// status is kOk.
[[nodiscard]] RigidFitResult fit_rigid(const ClusterPoints& reference_mm,
                                       const ClusterPoints& observed_mm, std::uint32_t visible_mask,
                                       const RigidFitParams& params = RigidFitParams{}) noexcept;

/// Same on raw arrays (count <= kMaxClusterMembers).
[[nodiscard]] RigidFitResult fit_rigid(const Vec3f* reference_mm, const Vec3f* observed_mm,
                                       std::size_t count, std::uint32_t visible_mask,
                                       const RigidFitParams& params = RigidFitParams{}) noexcept;

/// Weighted least squares: member i counts weights[i] times (> 0 and finite, else the fit fails
/// with kTooFewPoints); the centroids, the spread check and rms_residual_mm are weighted
/// (rms = sqrt(sum w e^2 / sum w)); max_residual_mm is not. weights == nullptr: every weight 1,
/// the same result as fit_rigid to the last bit.
[[nodiscard]] RigidFitResult fit_rigid_weighted(
    const Vec3f* reference_mm, const Vec3f* observed_mm, const float* weights, std::size_t count,
    std::uint32_t visible_mask, const RigidFitParams& params = RigidFitParams{}) noexcept;

/// Writes fit.transform.apply(reference_mm[i]) into observed_mm[i] for every member whose bit is
/// NOT set in visible_mask. Returns the number of members written (0 unless fit.status is kOk).
int predict_hidden(const RigidFitResult& fit, const ClusterPoints& reference_mm,
                   std::uint32_t visible_mask, ClusterPoints& observed_mm) noexcept;

}  // namespace core::dsp
