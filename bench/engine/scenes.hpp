// The scenes of the engine cost measurement (bench_engine and engine_callgrind use the same
// ones, so the time table and the instruction table describe the same work).
//   typical:   markers on rigid bodies of four, moving smoothly; each marker hidden for 5-60
//              frames with probability 0.25 per 2 s window (new source id after each gap);
//              ghosts live 3-40 frames, half within 10-60 mm of a marker, half anywhere.
//   anonymous: typical without source ids (every point has id 0).
//   packed:    adversarial: every marker and ghost inside a 3 mm ball (all points inside every
//              gate), no source ids, model learned from that geometry.
//   mismatch:  adversarial: the typical model, but the points packed as above (nothing fits the
//              model: identification from scratch under its work budget every frame).
// Callers: bench/engine/*.cpp. Host only (allocates). Units: mm, frames.
#pragma once

#include <cstddef>
#include <string>

#include "core/engine/marker_model.hpp"
#include "host_sim/synthetic_scene.hpp"

namespace bench_engine {

inline constexpr std::size_t kWarmupFrames = 400;  // 2 s: start-up identification excluded

struct Case {
  std::string kind;  // typical, anonymous, packed, mismatch
  std::size_t markers = 64;
  std::size_t ghosts = 16;
  int lag = 0;  // > 0: core::engine::LaggedEngine at this lag (bench_engine only)
};

inline host_sim::SceneOptions input_options(const Case& c) {
  host_sim::SceneOptions o;
  o.markers = c.markers;
  o.ghosts = c.ghosts;
  o.noise_mm = 0.3F;
  o.occlusion_probability = 0.25;
  o.source_ids = c.kind == "typical";
  if (c.kind == "packed" || c.kind == "mismatch") {
    o.packed = true;
    o.packed_radius_mm = 3.0F;
    o.noise_mm = 0.1F;
    o.occlusion_probability = 0.0;
  }
  return o;
}

/// The model the engine is configured with for this case.
inline core::engine::MarkerModel model_for(const Case& c) {
  host_sim::SceneOptions o = input_options(c);
  if (c.kind == "mismatch") {
    o.packed = false;
    o.noise_mm = 0.3F;
  }
  return host_sim::SyntheticScene(o).model();
}

}  // namespace bench_engine
