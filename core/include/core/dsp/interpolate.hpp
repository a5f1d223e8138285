// Gap interpolation through the visible samples around a gap (offline post-processing, or the
// real-time path once both ends are known). Knots t[0..n) strictly increasing, values y[0..n);
// the result is evaluated at query times tq[0..nq) into yq (outside the knots: the end pieces
// are continued, as SciPy's extrapolate=True).
//   linear  - numpy.interp between neighbouring knots
//   pchip   - scipy.interpolate.PchipInterpolator (Fritsch-Carlson harmonic-mean slopes, the
//             one-sided three-point shape-preserving end rule)
//   spline  - scipy.interpolate.CubicSpline, bc_type 'not-a-knot' or 'natural'
//   hermite - one cubic across the gap between the last knot before it and the first after it,
//             with end velocities from a least-squares polynomial over the knots on each side
//             (the smoothed neighbourhood), so noise at the boundary sample does not set the slope
// Callers: host_sim post fill, tests, benchmarks. Cost: O(n + nq * log n); the spline solves a
// tridiagonal system on caller scratch (interpolate_scratch_size(n) doubles); n <= kMaxKnots;
// no heap, no exceptions. Units: t in any time unit (s), y in any unit (mm); velocities y/t.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/status.hpp"

namespace core::dsp {

inline constexpr std::size_t kMaxKnots = 256;

enum class InterpMethod : std::uint8_t {
  kLinear = 0,
  kPchip = 1,
  kSplineNotAKnot = 2,
  kSplineNatural = 3,
  kHermite = 4,
};

[[nodiscard]] const char* to_string(InterpMethod m) noexcept;

/// Doubles of scratch any method needs for n knots.
[[nodiscard]] constexpr std::size_t interpolate_scratch_size(std::size_t n) noexcept {
  return 5 * n;
}

/// Evaluates the piecewise cubic Hermite interpolant with knot slopes d[0..n) (scipy's
/// CubicHermiteSpline / PPoly form) at tq into yq.
void eval_hermite(const double* t, const double* y, const double* d, std::size_t n,
                  const double* tq, double* yq, std::size_t nq) noexcept;

/// PchipInterpolator slopes into d[0..n).
[[nodiscard]] Status pchip_slopes(const double* t, const double* y, std::size_t n,
                                  double* d) noexcept;

/// CubicSpline slopes into d[0..n); scratch of 4 * n doubles. natural: second derivative 0 at
/// both ends; otherwise not-a-knot.
[[nodiscard]] Status spline_slopes(const double* t, const double* y, std::size_t n, bool natural,
                                   double* d, double* scratch, std::size_t scratch_len) noexcept;

struct HermiteOptions {
  /// Knots on each side used for the end velocity (the nearest ones); 0 = all given.
  std::size_t fit_samples = 0;
  /// Degree of the least-squares polynomial (1 = line, 2 = parabola, its slope at the boundary).
  int fit_degree = 2;
};

/// Interpolates through knots t/y. For kHermite the knots are n_before samples before the gap
/// followed by n - n_before after it (n_before is ignored by the other methods).
/// kInvalidArgument: n < 2, n > kMaxKnots, t not strictly increasing, null pointers, or
/// (hermite) no knot on one side; kTooLarge: scratch too small.
[[nodiscard]] Status interpolate(InterpMethod method, const double* t, const double* y,
                                 std::size_t n, std::size_t n_before, const double* tq, double* yq,
                                 std::size_t nq, double* scratch, std::size_t scratch_len,
                                 const HermiteOptions& hermite = {}) noexcept;

}  // namespace core::dsp
