// Synthetic scenes for the engine tests: rigid bodies of markers that translate and rotate, a
// model built exactly from their layout (clusters + every intra-body constraint), and helpers
// to build PointFrames with chosen source ids, hidden markers and ghosts.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/engine/marker_model.hpp"
#include "core/types.hpp"

namespace engine_test {

using core::Vec3f;
using core::engine::MarkerIndex;

struct Body {
  std::vector<int> markers;  // model indices
  std::vector<Vec3f> local;  // layout
  Vec3f origin = Vec3f::Zero();
  Vec3f vel_mm_per_frame = Vec3f::Zero();
  float spin_rad_per_frame = 0.0F;  // about z
};

struct Scene {
  std::vector<Body> bodies;
  std::size_t marker_count = 0;

  std::vector<Vec3f> positions(int frame) const {
    std::vector<Vec3f> p(marker_count, Vec3f::Zero());
    for (const Body& b : bodies) {
      const float a = b.spin_rad_per_frame * static_cast<float>(frame);
      const Eigen::Matrix3f r = Eigen::AngleAxisf(a, Vec3f::UnitZ()).toRotationMatrix();
      const Vec3f o = b.origin + b.vel_mm_per_frame * static_cast<float>(frame);
      for (std::size_t k = 0; k < b.markers.size(); ++k) {
        p[static_cast<std::size_t>(b.markers[k])] = o + r * b.local[k];
      }
    }
    return p;
  }
};

/// A model of the scene: one cluster per body with >= 3 markers (if `clusters`), every
/// intra-body pair as a constraint with std `std_mm` (if `constraints`).
inline core::engine::MarkerModel model_of(const Scene& s, bool clusters, bool constraints,
                                          float noise_mm = 0.3F, float std_mm = 0.5F) {
  core::engine::MarkerModel m;
  for (std::size_t i = 0; i < s.marker_count; ++i) {
    char name[8];
    name[0] = 'M';
    name[1] = static_cast<char>('A' + i / 26);
    name[2] = static_cast<char>('a' + i % 26);
    name[3] = '\0';
    (void)m.add_marker(name);
  }
  m.noise_mm = noise_mm;
  const std::vector<Vec3f> p0 = s.positions(0);
  for (const Body& b : s.bodies) {
    if (clusters && b.markers.size() >= 3) {
      std::vector<MarkerIndex> idx;
      for (int k : b.markers) {
        idx.push_back(static_cast<MarkerIndex>(k));
      }
      (void)m.add_cluster(idx.data(), b.local.data(), idx.size());
    }
    if (constraints) {
      for (std::size_t i = 0; i < b.markers.size(); ++i) {
        for (std::size_t j = i + 1; j < b.markers.size(); ++j) {
          const float d = (b.local[i] - b.local[j]).norm();
          (void)m.add_constraint(static_cast<MarkerIndex>(b.markers[i]),
                                 static_cast<MarkerIndex>(b.markers[j]), d, std_mm);
        }
      }
    }
  }
  float extent = 0.0F;
  for (std::size_t i = 0; i < p0.size(); ++i) {
    for (std::size_t j = i + 1; j < p0.size(); ++j) {
      extent = std::max(extent, (p0[i] - p0[j]).norm());
    }
  }
  m.extent_mm = extent;
  return m;
}

/// An irregular (chiral, non-planar) layout of n markers within ~radius mm.
inline std::vector<Vec3f> irregular_layout(std::size_t n, float radius, std::uint32_t seed) {
  std::vector<Vec3f> v;
  std::uint32_t x = seed * 2654435761U + 1U;
  auto next = [&x]() {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return static_cast<float>(x % 20001U) / 10000.0F - 1.0F;
  };
  for (std::size_t i = 0; i < n; ++i) {
    v.emplace_back(radius * next(), radius * next(), radius * next());
  }
  return v;
}

struct FrameBuilder {
  std::vector<std::uint32_t> ids;  // source id per marker (0 = anonymous)
  std::vector<bool> hidden;
  std::vector<Vec3f> ghosts;
  std::vector<std::uint32_t> ghost_ids;  // source id per ghost (0 when missing)

  explicit FrameBuilder(std::size_t n) : ids(n, 0), hidden(n, false) {
    for (std::size_t i = 0; i < n; ++i) {
      ids[i] = static_cast<std::uint32_t>(i + 1);
    }
  }
  /// Points in reverse marker order (so point index != marker index), ghosts last.
  /// truth[k] = marker of point k, -1 for ghosts.
  core::PointFrame build(const std::vector<Vec3f>& pos, std::uint64_t frame_number,
                         std::vector<int>* truth = nullptr) const {
    if (truth != nullptr) {
      truth->clear();
    }
    core::PointFrame f;
    f.frame_number = frame_number;
    f.stamp_us = frame_number * 5000U;
    for (std::size_t k = pos.size(); k-- > 0;) {
      if (hidden[k]) {
        continue;
      }
      core::Point p;
      p.pos_mm = pos[k];
      p.source_id = ids[k];
      (void)f.points.push_back(p);
      if (truth != nullptr) {
        truth->push_back(static_cast<int>(k));
      }
    }
    for (std::size_t k = 0; k < ghosts.size(); ++k) {
      core::Point p;
      p.pos_mm = ghosts[k];
      p.source_id = k < ghost_ids.size() ? ghost_ids[k] : 0U;
      (void)f.points.push_back(p);
      if (truth != nullptr) {
        truth->push_back(-1);
      }
    }
    return f;
  }
};

}  // namespace engine_test
