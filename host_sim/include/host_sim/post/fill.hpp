// Offline gap filling of a whole Recording: every interior gap of every marker (data on both
// sides) no longer than max_gap_frames is interpolated through the visible samples around it,
// each coordinate on its own, and the filled samples are marked SampleState::kFilled (residual
// 0, as C3D marks interpolated points). Gaps are filled in time order, so a filled gap serves
// as knots for the next one (the study's advice for close gaps). Leading/trailing gaps are left
// alone (nothing to interpolate towards). Callers: `gapless fill`, tests, studies.
// Cost: O(gaps * (knots + gap length)); host only. Units: positions mm, time in frames.
#pragma once

#include <cstddef>

#include "core/dsp/interpolate.hpp"
#include "host_sim/recording.hpp"

namespace host_sim::post {

struct FillOptions {
  /// Not-a-knot spline: least error on 5-10 frame gaps of real data (docs/FILTERS.md).
  core::dsp::InterpMethod method = core::dsp::InterpMethod::kSplineNotAKnot;
  /// Longest gap filled, frames; 0 = no limit.
  std::size_t max_gap_frames = 0;
  /// Visible samples used on each side of the gap (fewer when the neighbouring segment is
  /// shorter). Also the hermite end-velocity fit length. 0 = the measured best: 8 for hermite,
  /// 4 for the others.
  std::size_t knots_per_side = 0;
  /// Hermite end-velocity fit degree (1 line, 2 parabola).
  int hermite_fit_degree = 2;
};

struct FillReport {
  std::size_t gaps_filled = 0;
  std::size_t samples_filled = 0;
  std::size_t gaps_too_long = 0;  // interior gaps longer than max_gap_frames, left missing
  std::size_t edge_gaps = 0;      // leading/trailing gaps, left missing
};

/// Fills r in place. Throws host_sim::Error when knots_per_side exceeds core::dsp::kMaxKnots / 2.
FillReport fill_recording(Recording& r, const FillOptions& opt);

}  // namespace host_sim::post
