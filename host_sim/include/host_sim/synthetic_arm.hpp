// Synthetic capture of the study's six arm markers (shoulder S, upper arm UA, elbow E, inner /
// top / outer wrist IW, TW, OW) on a two-segment arm that swings and bends, with the study's
// mean inter-marker distances (approximately: the wrist triangle is placed to match the elbow
// distances, its sides come within ~2 mm) and optional skin-motion noise.
// Callers: `gapless demo`, tests. Cost: O(frames).
#pragma once

#include <cstdint>

#include "host_sim/recording.hpp"

namespace host_sim {

struct SyntheticArmOptions {
  double rate_hz = 200.0;
  double seconds = 10.0;
  double noise_mm = 0.5;  // per-coordinate Gaussian measurement noise (sigma)
  std::uint64_t seed = 1;
};

[[nodiscard]] Recording make_synthetic_arm(const SyntheticArmOptions& options);

}  // namespace host_sim
