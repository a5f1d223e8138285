// Kabsch/Horn rigid fit of a cluster (see core/include/core/dsp/rigid_fit.hpp).
#include "core/dsp/rigid_fit.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

namespace core::dsp {

const char* to_string(RigidFitStatus s) noexcept {
  switch (s) {
    case RigidFitStatus::kOk:
      return "ok";
    case RigidFitStatus::kTooFewPoints:
      return "too_few_points";
    case RigidFitStatus::kDegenerate:
      return "degenerate";
  }
  return "unknown";
}

RigidFitResult fit_rigid(const ClusterPoints& reference_mm, const ClusterPoints& observed_mm,
                         std::uint32_t visible_mask, const RigidFitParams& params) noexcept {
  if (reference_mm.size() != observed_mm.size()) {
    return RigidFitResult{};
  }
  return fit_rigid(reference_mm.data(), observed_mm.data(), reference_mm.size(), visible_mask,
                   params);
}

RigidFitResult fit_rigid(const Vec3f* reference_mm, const Vec3f* observed_mm, std::size_t count,
                         std::uint32_t visible_mask, const RigidFitParams& params) noexcept {
  return fit_rigid_weighted(reference_mm, observed_mm, nullptr, count, visible_mask, params);
}

RigidFitResult fit_rigid_weighted(const Vec3f* reference_mm, const Vec3f* observed_mm,
                                  const float* weights, std::size_t count,
                                  std::uint32_t visible_mask,
                                  const RigidFitParams& params) noexcept {
  RigidFitResult r{};
  if (reference_mm == nullptr || observed_mm == nullptr || count > kMaxClusterMembers) {
    return r;
  }
  auto visible = [&](std::size_t i) { return ((visible_mask >> i) & 1U) != 0U; };
  // Unweighted: every weight is exactly 1, so the sums below are the plain ones.
  auto weight = [&](std::size_t i) {
    return weights != nullptr ? static_cast<double>(weights[i]) : 1.0;
  };
  int k = 0;
  double wsum = 0.0;
  Eigen::Vector3d cref = Eigen::Vector3d::Zero();
  Eigen::Vector3d cobs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < count; ++i) {
    if (visible(i)) {
      const double w = weight(i);
      if (!(w > 0.0) || !std::isfinite(w)) {
        return r;  // a weight must be positive and finite
      }
      cref += w * reference_mm[i].cast<double>();
      cobs += w * observed_mm[i].cast<double>();
      wsum += w;
      ++k;
    }
  }
  r.used = k;
  if (k < 3) {
    return r;
  }
  cref /= wsum;
  cobs /= wsum;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < count; ++i) {
    if (visible(i)) {
      const double w = weight(i);
      const Eigen::Vector3d a = reference_mm[i].cast<double>() - cref;
      const Eigen::Vector3d b = observed_mm[i].cast<double>() - cobs;
      scatter += w * a * a.transpose();
      h += w * a * b.transpose();
    }
  }
  // Eigenvalues ascending: [1] is the spread across the best line through the reference members.
  // The check needs the eigen solver only near the threshold: with l0 <= l1 <= l2 >= 0,
  // minors = l0 l1 + l0 l2 + l1 l2 (the sum of the principal 2x2 minors) <= 3 l1 l2 <=
  // 3 l1 trace, so l1 >= minors / (3 trace). When that bound clears the threshold by far more than
  // the rounding of the minors and of the solver (relative 1e-9 of the trace against ~1e-15), the
  // solver would pass too: same decision, no iterative solve (most fits of a well-spread cluster).
  const double min_spread = static_cast<double>(params.min_spread_mm);
  const double kd = wsum;
  const double trace = scatter(0, 0) + scatter(1, 1) + scatter(2, 2);
  const double minors = (scatter(0, 0) * scatter(1, 1) - scatter(0, 1) * scatter(0, 1)) +
                        (scatter(0, 0) * scatter(2, 2) - scatter(0, 2) * scatter(0, 2)) +
                        (scatter(1, 1) * scatter(2, 2) - scatter(1, 2) * scatter(1, 2));
  const bool spread_clear = minors > 3.0 * trace * (kd * min_spread * min_spread + 1e-9 * trace);
  if (!spread_clear) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter, Eigen::EigenvaluesOnly);
    const double across = eig.eigenvalues()(1) / kd;
    if (!(across >= min_spread * min_spread)) {
      r.status = RigidFitStatus::kDegenerate;
      return r;
    }
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d u = svd.matrixU();
  const Eigen::Matrix3d v = svd.matrixV();
  const double d = (v * u.transpose()).determinant();
  Eigen::Matrix3d fix = Eigen::Matrix3d::Identity();
  if (d < 0.0) {
    fix(2, 2) = -1.0;
    r.reflection_fixed = true;
  }
  const Eigen::Matrix3d rot = v * fix * u.transpose();
  const Eigen::Vector3d t = cobs - rot * cref;
  r.transform.rotation = rot.cast<float>();
  r.transform.translation_mm = t.cast<float>();
  double sum2 = 0.0;
  double max2 = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    if (visible(i)) {
      const Eigen::Vector3d e =
          rot * reference_mm[i].cast<double>() + t - observed_mm[i].cast<double>();
      const double e2 = e.squaredNorm();
      sum2 += weight(i) * e2;
      max2 = e2 > max2 ? e2 : max2;
    }
  }
  r.rms_residual_mm = static_cast<float>(std::sqrt(sum2 / wsum));
  r.max_residual_mm = static_cast<float>(std::sqrt(max2));
  r.status = RigidFitStatus::kOk;
  return r;
}

int predict_hidden(const RigidFitResult& fit, const ClusterPoints& reference_mm,
                   std::uint32_t visible_mask, ClusterPoints& observed_mm) noexcept {
  if (fit.status != RigidFitStatus::kOk || observed_mm.size() != reference_mm.size()) {
    return 0;
  }
  int n = 0;
  for (std::size_t i = 0; i < reference_mm.size(); ++i) {
    if (((visible_mask >> i) & 1U) == 0U) {
      observed_mm[i] = fit.transform.apply(reference_mm[i]);
      ++n;
    }
  }
  return n;
}

}  // namespace core::dsp
