// Offline filtering of a whole Recording: every marker, every coordinate, every visible segment
// (maximal run of present samples, measured or filled) on its own; never across a gap. The
// generic driver for_each_segment() hands each segment to a callable, so other smoothers
// (Kalman/RTS) plug in with a few lines; filter_recording() is the Butterworth user of it.
// Callers: `gapless filter`, tests, studies. Cost: O(samples) plus one scratch buffer per
// segment (allocates; host only). Units: positions mm, rates and cut-offs Hz.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "core/dsp/butterworth.hpp"
#include "core/dsp/zero_phase.hpp"
#include "host_sim/recording.hpp"

namespace host_sim::post {

/// A maximal run of present samples of one marker: frames [first, first + count).
struct Segment {
  std::size_t marker = 0;
  std::size_t first = 0;
  std::size_t count = 0;
};

/// The segments of one marker, in time order.
[[nodiscard]] std::vector<Segment> segments(const Recording& r, std::size_t marker);

/// One coordinate of one segment: in[0..n) -> out[0..n) (out starts as a copy of in).
using CoordinateFn =
    std::function<void(const Segment& seg, int coord, const double* in, double* out)>;
/// All three coordinates of one segment, row-major xyz: in[3 * i + c] -> out[3 * i + c].
using SegmentXyzFn = std::function<void(const Segment& seg, const double* in, double* out)>;

struct SegmentStats {
  std::size_t segments = 0;  // segments handed to the callable
  std::size_t samples = 0;   // samples in them
  std::size_t skipped = 0;   // segments shorter than min_samples, left unchanged
};

/// Runs fn on every coordinate of every segment with at least min_samples samples and writes
/// the result back (float mm). Sample states are not changed.
SegmentStats for_each_segment(Recording& r, const CoordinateFn& fn, std::size_t min_samples = 1);
/// As above with all three coordinates at once.
SegmentStats for_each_segment_xyz(Recording& r, const SegmentXyzFn& fn,
                                  std::size_t min_samples = 1);

struct FilterOptions {
  core::dsp::BandType band = core::dsp::BandType::kLowPass;
  double cutoff_hz = 6.0;
  int order = 4;
  /// true: one causal pass (real-time behaviour: lag, starts in steady state at the first
  /// sample); false: zero-phase forward-backward.
  bool causal = false;
  core::dsp::EndMode end_mode = core::dsp::EndMode::kQuadratic;
  /// Segments shorter than this are left unfiltered; 0 = order + 2 (below that a filter
  /// changes nothing useful, see docs/METHOD.md).
  std::size_t min_samples = 0;
};

struct FilterReport {
  core::dsp::Sos sos;  // the designed cascade
  SegmentStats stats;
};

/// Filters r in place. Throws host_sim::Error when the recording has no rate or the
/// order/cut-off are invalid for it (the message names the values and the limit).
FilterReport filter_recording(Recording& r, const FilterOptions& opt);

}  // namespace host_sim::post
