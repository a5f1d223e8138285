// SosFilter: a streaming causal cascade of second-order sections (direct form II transposed, as
// scipy.signal.sosfilt), with the steady-state initial condition of scipy.signal.sosfilt_zi so
// that a constant input starts without a transient. Callers: the real-time path (configure once,
// then step per sample) and the zero-phase filter. Cost: step() is 5 multiply-adds per section
// (at most 4 sections), fixed state, no heap, no exceptions. Units: whatever the samples carry.
// State and coefficients are double: float32 loses the low-frequency poles (4 Hz at 200 Hz).
#pragma once

#include <array>
#include <cstddef>

#include "core/dsp/butterworth.hpp"
#include "core/status.hpp"

namespace core::dsp {

/// Per-section state (z0, z1) of a transposed direct form II cascade.
using SosState = std::array<std::array<double, 2>, kMaxSections>;

/// sosfilt_zi: the state for a unit step in steady state (multiply by the input level).
void steady_state_unit(const Sos& sos, SosState& zi) noexcept;

class SosFilter {
 public:
  /// Takes the coefficients (copied) and zeroes the state. kInvalidArgument for an empty cascade.
  [[nodiscard]] Status configure(const Sos& sos) noexcept;

  /// Zero state: the output starts from 0 (a step input rings in).
  void reset() noexcept;
  /// State as if `x0` had been the input forever: the first outputs equal x0 * DC gain.
  void reset_steady(double x0) noexcept;

  /// One sample in, one sample out. Before configure() it passes the input through.
  [[nodiscard]] double step(double x) noexcept {
    for (std::size_t s = 0; s < n_; ++s) {
      const Section& c = sos_[s];
      std::array<double, 2>& z = z_[s];
      const double y = c.b0 * x + z[0];
      z[0] = c.b1 * x - c.a1 * y + z[1];
      z[1] = c.b2 * x - c.a2 * y;
      x = y;
    }
    return x;
  }

  /// step() over n samples; in and out may be the same buffer.
  void process(const double* in, double* out, std::size_t n) noexcept;

  [[nodiscard]] std::size_t sections() const noexcept { return n_; }
  [[nodiscard]] const SosState& state() const noexcept { return z_; }

 private:
  std::array<Section, kMaxSections> sos_{};
  SosState z_{};
  SosState zi_unit_{};
  std::size_t n_ = 0;
};

}  // namespace core::dsp
