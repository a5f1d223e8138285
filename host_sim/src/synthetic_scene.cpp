#include "host_sim/synthetic_scene.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "host_sim/error.hpp"

namespace host_sim {
namespace {

constexpr std::uint64_t kWindowFrames = 400;  // occlusion window (2 s at 200 Hz)
constexpr std::size_t kBodySize = 4;
constexpr float kGridMm = 700.0F;

std::uint64_t mix(std::uint64_t x) {
  // splitmix64 finaliser: a stateless hash, so frame f never depends on earlier frames.
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31U);
}

std::uint64_t hash(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0, std::uint64_t c = 0) {
  return mix(mix(mix(mix(seed) ^ a) ^ b) ^ c);
}

/// Uniform in [0, 1).
float unit(std::uint64_t h) {
  return static_cast<float>(h >> 40U) * (1.0F / 16777216.0F);
}

float uniform(std::uint64_t h, float lo, float hi) {
  return lo + (hi - lo) * unit(h);
}

float gaussian(std::uint64_t h) {
  const double u1 = (static_cast<double>(h >> 11U) + 1.0) * (1.0 / 9007199254740993.0);
  const double u2 = static_cast<double>(mix(h) >> 11U) * (1.0 / 9007199254740992.0);
  return static_cast<float>(std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2));
}

core::Vec3f random_direction(std::uint64_t h) {
  core::Vec3f d(gaussian(hash(h, 1)), gaussian(hash(h, 2)), gaussian(hash(h, 3)));
  const float n = d.norm();
  return n > 1e-6F ? core::Vec3f(d / n) : core::Vec3f(core::Vec3f::UnitX());
}

}  // namespace

SyntheticScene::SyntheticScene(const SceneOptions& options) : o_(options) {
  if (o_.markers == 0 || o_.markers > core::kMaxMarkers) {
    throw Error("synthetic scene: markers: expected 1.." + std::to_string(core::kMaxMarkers) +
                ", found " + std::to_string(o_.markers));
  }
  if (o_.markers + o_.ghosts > core::kMaxPoints) {
    throw Error("synthetic scene: markers + ghosts: expected at most " +
                std::to_string(core::kMaxPoints) + ", found " +
                std::to_string(o_.markers + o_.ghosts));
  }
  if (!(o_.rate_hz > 0.0)) {
    throw Error("synthetic scene: rate_hz: expected > 0");
  }
  const std::size_t n_bodies = (o_.markers + kBodySize - 1) / kBodySize;
  const auto nx = static_cast<std::size_t>(std::ceil(std::cbrt(static_cast<double>(n_bodies))));
  body_of_.resize(o_.markers);
  slot_of_.resize(o_.markers);
  names_.resize(o_.markers);
  lo_mm_ = core::Vec3f::Constant(1e9F);
  hi_mm_ = core::Vec3f::Constant(-1e9F);
  for (std::size_t b = 0; b < n_bodies; ++b) {
    Body body;
    const std::uint64_t hb = hash(o_.seed, 100, b);
    if (o_.packed) {
      // Every body shares one slow motion around one centre; no spin.
      body.base_mm = core::Vec3f(0.0F, 0.0F, 1000.0F);
      body.amp_mm = core::Vec3f(20.0F, 15.0F, 10.0F);
      body.freq_hz = core::Vec3f(0.3F, 0.25F, 0.2F);
    } else {
      const std::size_t ix = b % nx;
      const std::size_t iy = (b / nx) % nx;
      const std::size_t iz = b / (nx * nx);
      body.base_mm = core::Vec3f(kGridMm * static_cast<float>(ix), kGridMm * static_cast<float>(iy),
                                 800.0F + kGridMm * static_cast<float>(iz));
      for (int k = 0; k < 3; ++k) {
        body.amp_mm[k] = uniform(hash(hb, 1, static_cast<std::uint64_t>(k)), 80.0F, 200.0F);
        body.freq_hz[k] = uniform(hash(hb, 2, static_cast<std::uint64_t>(k)), 0.3F, 1.0F);
        body.phase_rad[k] = uniform(hash(hb, 3, static_cast<std::uint64_t>(k)), 0.0F, 6.2831853F);
      }
      body.axis = random_direction(hash(hb, 4));
      body.spin_rad_per_s = uniform(hash(hb, 5), 0.5F, 1.5F);
    }
    for (std::size_t m = b * kBodySize; m < std::min(o_.markers, (b + 1) * kBodySize); ++m) {
      core::Vec3f p = core::Vec3f::Zero();
      for (std::uint64_t attempt = 0; attempt < 200; ++attempt) {
        const std::uint64_t hm = hash(o_.seed, 200 + attempt, m);
        if (o_.packed) {
          const float r = o_.packed_radius_mm * 0.8F * std::cbrt(unit(hash(hm, 9)));
          p = random_direction(hm) * r;
          break;
        }
        p = random_direction(hm) * uniform(hash(hm, 9), 50.0F, 90.0F);
        bool ok = true;
        for (const core::Vec3f& q : body.layout_mm) {
          ok = ok && (p - q).norm() >= 30.0F;
        }
        if (ok) {
          break;
        }
      }
      body_of_[m] = b;
      slot_of_[m] = body.markers.size();
      body.markers.push_back(m);
      body.layout_mm.push_back(p);
      char name[32];
      std::snprintf(name, sizeof name, "B%02zu_M%zu", b, m - b * kBodySize);
      names_[m] = name;
    }
    const core::Vec3f reach = body.amp_mm + core::Vec3f::Constant(100.0F);
    lo_mm_ = lo_mm_.cwiseMin(body.base_mm - reach);
    hi_mm_ = hi_mm_.cwiseMax(body.base_mm + reach);
    bodies_.push_back(std::move(body));
  }
}

core::Vec3f SyntheticScene::marker_mm(std::size_t m, std::uint64_t f) const {
  const Body& b = bodies_[body_of_[m]];
  const double t_s = static_cast<double>(f) / o_.rate_hz;
  core::Vec3f c = b.base_mm;
  for (int k = 0; k < 3; ++k) {
    c[k] += b.amp_mm[k] * static_cast<float>(std::sin(2.0 * std::numbers::pi *
                                                          static_cast<double>(b.freq_hz[k]) * t_s +
                                                      static_cast<double>(b.phase_rad[k])));
  }
  const auto angle = static_cast<float>(static_cast<double>(b.spin_rad_per_s) * t_s);
  const Eigen::Matrix3f r = Eigen::AngleAxisf(angle, b.axis).toRotationMatrix();
  return c + r * b.layout_mm[slot_of_[m]];
}

bool SyntheticScene::visible(std::size_t m, std::uint64_t f) const {
  if (!(o_.occlusion_probability > 0.0)) {
    return true;
  }
  const std::uint64_t w = f / kWindowFrames;
  const std::uint64_t h = hash(o_.seed, 300, m, w);
  if (static_cast<double>(unit(h)) >= o_.occlusion_probability) {
    return true;
  }
  const std::uint64_t len = 5 + mix(h) % 56;
  const std::uint64_t start = mix(h ^ 1U) % (kWindowFrames - len);
  const std::uint64_t local = f % kWindowFrames;
  return local < start || local >= start + len;
}

std::uint32_t SyntheticScene::marker_source_id(std::size_t m, std::uint64_t f) const {
  if (!o_.source_ids) {
    return 0;
  }
  // The capture system starts a new trajectory (new id) after every hidden run.
  std::uint64_t runs = 0;
  if (o_.occlusion_probability > 0.0) {
    const std::uint64_t w_now = f / kWindowFrames;
    for (std::uint64_t w = 0; w <= w_now; ++w) {
      const std::uint64_t h = hash(o_.seed, 300, m, w);
      if (static_cast<double>(unit(h)) >= o_.occlusion_probability) {
        continue;
      }
      const std::uint64_t len = 5 + mix(h) % 56;
      const std::uint64_t start = mix(h ^ 1U) % (kWindowFrames - len);
      if (w < w_now || f % kWindowFrames >= start + len) {
        ++runs;
      }
    }
  }
  return static_cast<std::uint32_t>((m + 1) + 1000U * runs);
}

core::Vec3f SyntheticScene::ghost_mm(std::size_t g, std::uint64_t f, std::uint32_t& id) const {
  const std::uint64_t hg = hash(o_.seed, 400, g);
  const std::uint64_t life = 3 + hg % 38;
  const std::uint64_t seg = (f + mix(hg) % life) / life;
  const std::uint64_t hs = hash(hg, seg);
  id = o_.source_ids ? static_cast<std::uint32_t>(0x40000000U + (g << 16U) + (seg & 0xFFFFU)) : 0U;
  if (o_.packed) {
    const core::Vec3f centre = marker_mm(0, f) - bodies_[0].layout_mm[0];
    const float r = o_.packed_radius_mm * std::cbrt(unit(hash(hs, 1)));
    return centre + random_direction(hash(hs, 2)) * r;
  }
  if ((hs & 1U) == 0U) {  // near a marker, following it
    const std::size_t m = static_cast<std::size_t>(mix(hs) % o_.markers);
    return marker_mm(m, f) + random_direction(hash(hs, 3)) * uniform(hash(hs, 4), 10.0F, 60.0F);
  }
  core::Vec3f p;
  for (int k = 0; k < 3; ++k) {
    p[k] = uniform(hash(hs, 5, static_cast<std::uint64_t>(k)), lo_mm_[k], hi_mm_[k]);
  }
  return p;
}

core::Vec3f SyntheticScene::noise(std::uint64_t a, std::uint64_t b) const {
  const std::uint64_t h = hash(o_.seed, 500, a, b);
  return core::Vec3f(gaussian(hash(h, 1)), gaussian(hash(h, 2)), gaussian(hash(h, 3))) *
         o_.noise_mm;
}

void SyntheticScene::frame(std::uint64_t f, core::PointFrame& out) const {
  out.frame_number = f + 1;
  out.stamp_us =
      static_cast<std::uint64_t>(std::llround(static_cast<double>(f) * 1e6 / o_.rate_hz));
  out.points.clear();
  for (std::size_t m = 0; m < o_.markers; ++m) {
    if (!visible(m, f)) {
      continue;
    }
    core::Point p;
    p.pos_mm = marker_mm(m, f) + noise(f, m);
    p.source_id = marker_source_id(m, f);
    (void)out.points.push_back(p);
  }
  for (std::size_t g = 0; g < o_.ghosts; ++g) {
    core::Point p;
    p.pos_mm = ghost_mm(g, f, p.source_id) + noise(f, 1000 + g);
    (void)out.points.push_back(p);
  }
  // Capture systems do not sort their points by marker: shuffle (Fisher-Yates, hashed).
  for (std::size_t i = out.points.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(hash(o_.seed, 600, f, i) % i);
    std::swap(out.points[i - 1], out.points[j]);
  }
}

core::engine::MarkerModel SyntheticScene::model() const {
  core::engine::MarkerModel model;
  for (std::size_t m = 0; m < o_.markers; ++m) {
    (void)model.add_marker(names_[m].c_str());
  }
  model.noise_mm = std::max(o_.noise_mm, 0.05F);
  model.rate_hz = static_cast<float>(o_.rate_hz);
  const float std_mm = std::max(0.5F, 1.5F * model.noise_mm);
  for (const Body& b : bodies_) {
    std::vector<core::engine::MarkerIndex> idx;
    for (std::size_t m : b.markers) {
      idx.push_back(static_cast<core::engine::MarkerIndex>(m));
    }
    if (idx.size() >= 3) {
      (void)model.add_cluster(idx.data(), b.layout_mm.data(), idx.size());
    }
    for (std::size_t i = 0; i < idx.size(); ++i) {
      for (std::size_t j = i + 1; j < idx.size(); ++j) {
        const float d = (b.layout_mm[i] - b.layout_mm[j]).norm();
        if (d > 0.0F) {
          (void)model.add_constraint(idx[i], idx[j], d, std_mm);
        }
      }
    }
  }
  float extent = 0.0F;
  for (std::uint64_t f = 0; f < 2000; f += 50) {
    for (std::size_t i = 0; i < o_.markers; ++i) {
      for (std::size_t j = i + 1; j < o_.markers; ++j) {
        extent = std::max(extent, (marker_mm(i, f) - marker_mm(j, f)).norm());
      }
    }
  }
  model.extent_mm = extent;
  return model;
}

Recording SyntheticScene::recording(std::size_t frames) const {
  Recording r;
  r.rate_hz = o_.rate_hz;
  r.format = "synthetic";
  r.resize(frames, o_.markers);
  r.names = names_;
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t m = 0; m < o_.markers; ++m) {
      if (visible(m, f)) {
        const core::Vec3f p = marker_mm(m, f) + noise(f, m);
        r.set(f, m, p, SampleState::kMeasured);
      }
    }
  }
  return r;
}

}  // namespace host_sim
