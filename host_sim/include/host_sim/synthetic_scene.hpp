// SyntheticScene: a deterministic capture scene for the engine benchmark, the callgrind driver
// and `gapless probe-latency`. Markers sit in rigid bodies of four (irregular layouts of
// 50-90 mm radius, pairwise >= 30 mm apart), bodies on a 700 mm grid, each moving smoothly
// (sinusoidal translation of 80-200 mm amplitude at 0.3-1.0 Hz, spin about its own axis at
// 0.5-1.5 rad/s). Optional occlusions (per marker and 2 s window, a hidden run of 5-60 frames
// with probability `occlusion_probability`; a new source id after each run), `ghosts` extra
// points per frame (each lives 3-40 frames; half follow a marker at 10-60 mm, half sit
// anywhere in the scene), Gaussian noise, point order shuffled per frame. `packed` puts every
// marker and ghost inside a ball of `packed_radius_mm` (adversarial: all points in one gate).
// Frame f is a pure function of f (no state), so any frame can be built in any order.
// Callers: bench/engine, host_sim/src/cmd_probe.cpp, tests. Host side: may allocate.
// Cost: frame() O(markers + ghosts); model() O(markers); recording() O(frames x markers).
// Units: mm, µs, frames.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/engine/marker_model.hpp"
#include "core/types.hpp"
#include "host_sim/recording.hpp"

namespace host_sim {

struct SceneOptions {
  std::size_t markers = 64;  // 1..core::kMaxMarkers
  std::size_t ghosts = 0;    // ghost points per frame
  double rate_hz = 200.0;
  float noise_mm = 0.3F;  // per coordinate, 1 sigma
  double occlusion_probability = 0.0;
  bool source_ids = true;  // false: every point anonymous (source id 0)
  bool packed = false;
  float packed_radius_mm = 3.0F;
  std::uint64_t seed = 1;
};

class SyntheticScene {
 public:
  /// Throws host_sim::Error when markers is 0 or above core::kMaxMarkers, or markers + ghosts
  /// exceeds core::kMaxPoints.
  explicit SyntheticScene(const SceneOptions& options);

  [[nodiscard]] const SceneOptions& options() const noexcept { return o_; }
  [[nodiscard]] std::size_t marker_count() const noexcept { return o_.markers; }
  [[nodiscard]] const std::string& name(std::size_t m) const noexcept { return names_[m]; }
  /// True position of marker m at frame f (no noise).
  [[nodiscard]] core::Vec3f marker_mm(std::size_t m, std::uint64_t f) const;
  [[nodiscard]] bool visible(std::size_t m, std::uint64_t f) const;
  /// Input frame f: frame_number f + 1, stamp f / rate; visible markers + ghosts, noisy, shuffled.
  void frame(std::uint64_t f, core::PointFrame& out) const;
  /// The exact model: one cluster per body, every intra-body pair as a distance constraint.
  [[nodiscard]] core::engine::MarkerModel model() const;
  /// `frames` frames of the labeled markers (noisy, occlusions missing; no ghosts).
  [[nodiscard]] Recording recording(std::size_t frames) const;

 private:
  struct Body {
    std::vector<std::size_t> markers;
    std::vector<core::Vec3f> layout_mm;
    core::Vec3f base_mm = core::Vec3f::Zero();
    core::Vec3f amp_mm = core::Vec3f::Zero();
    core::Vec3f freq_hz = core::Vec3f::Zero();
    core::Vec3f phase_rad = core::Vec3f::Zero();
    core::Vec3f axis = core::Vec3f::UnitZ();
    float spin_rad_per_s = 0.0F;
  };
  [[nodiscard]] std::uint32_t marker_source_id(std::size_t m, std::uint64_t f) const;
  [[nodiscard]] core::Vec3f ghost_mm(std::size_t g, std::uint64_t f, std::uint32_t& id) const;
  [[nodiscard]] core::Vec3f noise(std::uint64_t a, std::uint64_t b) const;

  SceneOptions o_;
  std::vector<Body> bodies_;
  std::vector<std::size_t> body_of_;  // marker -> body
  std::vector<std::size_t> slot_of_;  // marker -> index inside its body
  std::vector<std::string> names_;
  core::Vec3f lo_mm_ = core::Vec3f::Zero();  // scene box (ghosts anywhere)
  core::Vec3f hi_mm_ = core::Vec3f::Zero();
};

}  // namespace host_sim
