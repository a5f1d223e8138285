// Distance-constraint correction and pair statistics (see distance_constraints.hpp).
#include "core/dsp/distance_constraints.hpp"

#include <cmath>

namespace core::dsp {
namespace {

// A prediction moved exactly to the mean distance lands within a few ulps of it; this slack keeps
// constraints with std = 0 from re-firing on rounding alone.
float slack_mm(float mean_mm) noexcept {
  return 1.0e-5F * mean_mm + 1.0e-5F;
}

}  // namespace

DistanceCorrectionResult correct_distances(const Vec3f& predicted_mm,
                                           const NeighbourList& neighbours,
                                           const DistanceCorrectionParams& params) noexcept {
  DistanceCorrectionResult r{};
  r.pos_mm = predicted_mm;
  const int max_iter = params.max_iterations > 0 ? params.max_iterations : 1;
  for (int iter = 1; iter <= max_iter; ++iter) {
    bool changed = false;
    for (const DistanceConstraint& c : neighbours) {
      if (!(c.mean_mm > 0.0F)) {
        continue;
      }
      const Vec3f d = r.pos_mm - c.neighbour_mm;
      const float dist = d.norm();
      if (!(dist > 0.0F) || !std::isfinite(dist)) {
        continue;
      }
      const float margin = params.margin_std * c.std_mm + slack_mm(c.mean_mm);
      const bool too_far = dist > c.mean_mm + margin;
      const bool too_close = params.correct_too_close && dist < c.mean_mm - margin;
      if (too_far || too_close) {
        r.pos_mm = c.neighbour_mm + d * (c.mean_mm / dist);
        ++r.corrections;
        changed = true;
      }
    }
    r.iterations = iter;
    if (!changed) {
      r.converged = true;
      break;
    }
  }
  return r;
}

int count_violations(const Vec3f& pos_mm, const NeighbourList& neighbours,
                     float margin_std) noexcept {
  int n = 0;
  for (const DistanceConstraint& c : neighbours) {
    if (!(c.mean_mm > 0.0F)) {
      continue;
    }
    const float dist = (pos_mm - c.neighbour_mm).norm();
    const float margin = margin_std * c.std_mm + slack_mm(c.mean_mm);
    if (dist > c.mean_mm + margin || dist < c.mean_mm - margin) {
      ++n;
    }
  }
  return n;
}

void DistanceStats::add(double distance_mm) noexcept {
  ++n_;
  const double delta = distance_mm - mean_;
  mean_ += delta / static_cast<double>(n_);
  m2_ += delta * (distance_mm - mean_);
}

float DistanceStats::std_mm() const noexcept {
  if (n_ < 2) {
    return 0.0F;
  }
  const double v = m2_ / static_cast<double>(n_);
  return static_cast<float>(std::sqrt(v > 0.0 ? v : 0.0));
}

}  // namespace core::dsp
