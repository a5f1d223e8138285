// Zero-phase (forward-backward) filtering of one contiguous segment. EndMode::kOdd is exactly
// scipy.signal.sosfiltfilt(sos, x, padtype='odd') (padlen = 3 * (2 * sections + 1 - first-order
// sections), steady-state initial conditions from sosfilt_zi). The other modes pad the ends with
// a continuation fitted to the last samples, which removes most of the end-of-data deviation of
// the odd reflection (numbers in docs/FILTERS.md). Callers: offline post-processing (host_sim
// post), tests, benchmarks. Cost: 2 * (n + 2 * pad) filter steps plus O(fit) for the end fits;
// caller-provided scratch of zero_phase_scratch_size() doubles; no heap, no exceptions.
// Units: samples (pad, fit lengths); values in whatever unit x carries.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/dsp/butterworth.hpp"
#include "core/status.hpp"

namespace core::dsp {

enum class EndMode : std::uint8_t {
  kOdd = 0,        // SciPy's default: point reflection about the raw end sample, short pad
  kOddFit = 1,     // point reflection about a least-squares line's end value, long pad (<= n-1)
  kLinear = 2,     // continue a least-squares line through the last fit samples, long pad
  kQuadratic = 3,  // continue a least-squares parabola through the last fit samples, long pad
};

[[nodiscard]] const char* to_string(EndMode m) noexcept;

struct ZeroPhaseOptions {
  /// kQuadratic measured best on real marker data (docs/FILTERS.md); kOdd reproduces SciPy.
  EndMode end = EndMode::kQuadratic;
  /// Padding per side in samples; 0 = mode default (kOdd: SciPy's padlen; the others:
  /// settle_samples(sos)). Reflection modes are limited to n - 1 (they mirror real samples).
  std::size_t pad_samples = 0;
  /// Samples used by the end fits (kOddFit, kLinear, kQuadratic); 0 = kDefaultFitSamples.
  /// Use end_fit_samples(cutoff, rate) when the cut-off is known.
  std::size_t fit_samples = 0;
  /// Segments shorter than this are copied unchanged (a filter cannot do anything useful on
  /// them). Values below 2 act as 2.
  std::size_t min_samples = 2;
};

inline constexpr std::size_t kDefaultFitSamples = 10;

/// The end-fit length that measured best on real marker data: 0.3 of a cut-off period
/// (0.3 * rate / cutoff samples), at least 3. 0 for a bad cut-off.
[[nodiscard]] std::size_t end_fit_samples(double cutoff_hz, double rate_hz) noexcept;

/// SciPy's default padlen for this cascade: 3 * (2 * sections + 1 - min(#b2 == 0, #a2 == 0)).
[[nodiscard]] std::size_t scipy_padlen(const Sos& sos) noexcept;
/// Samples until the slowest pole's impulse response has decayed to 1e-3.
[[nodiscard]] std::size_t settle_samples(const Sos& sos) noexcept;
/// Padding per side actually used for a segment of n samples.
[[nodiscard]] std::size_t zero_phase_pad(const Sos& sos, std::size_t n,
                                         const ZeroPhaseOptions& opt) noexcept;
/// Doubles of scratch zero_phase_filter() needs for n samples: n + 2 * pad.
[[nodiscard]] std::size_t zero_phase_scratch_size(const Sos& sos, std::size_t n,
                                                  const ZeroPhaseOptions& opt) noexcept;

/// Filters x[0..n) forward and backward into y[0..n) (y may equal x).
/// kInvalidArgument: empty cascade or null pointers with n > 0; kTooLarge: scratch too small.
/// Segments with n < max(2, min_samples) are copied unchanged (kOk).
[[nodiscard]] Status zero_phase_filter(const Sos& sos, const double* x, double* y, std::size_t n,
                                       double* scratch, std::size_t scratch_len,
                                       const ZeroPhaseOptions& opt = {}) noexcept;

}  // namespace core::dsp
