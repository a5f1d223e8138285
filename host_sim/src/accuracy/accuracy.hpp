// Gap-filling accuracy on real recordings: artificial gaps are cut into complete marker
// trajectories at random places (fixed seed) and every predictor (real-time extrapolation) and
// interpolator (post-processing) is scored against the real data that was removed. Also the
// Kalman noise measurement (likelihood / prediction error over a grid of noise values).
// Callers: bench/accuracy/gapless_accuracy (writes docs/ACCURACY.md and the KALMAN.md tables).
// Cost: seconds per recording (host only, allocates). Units: mm, frames.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace host_sim::accuracy {

struct Options {
  std::vector<int> gaps = {5, 10, 15, 20, 25, 30, 60};  // gap lengths (frames)
  int trials_per_marker = 6;  // random gap places per marker and gap length
  std::uint32_t seed = 20261213;
  int history = 64;        // frames needed before a gap (the predictor's ring)
  int context_after = 10;  // frames needed after a gap (interpolators' knots)
  int knots_each_side = 10;
  float rigid_std_mm = 3.0F;  // a marker "has a rigid cluster" when its 3 most stable
                              // neighbours' distance std averages below this
};

/// Runs the gap study on the given recordings (paths) and writes Markdown tables to `out`.
void run_gap_study(const std::vector<std::string>& paths, const Options& opt, std::ostream& out);

/// Measures Kalman noise parameters per order on complete markers and writes Markdown to `out`.
void run_kalman_tuning(const std::vector<std::string>& paths, const Options& opt,
                       std::ostream& out);

}  // namespace host_sim::accuracy
