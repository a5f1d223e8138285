// Butterworth low-/high-pass design as second-order sections, equal to
// scipy.signal.butter(order, fc, btype, fs=rate, output='sos') (analog prototype poles, bilinear
// transform with pre-warping, zpk2sos pairing 'nearest' with the same section order and the gain
// in the first section). Callers: configure-time code (filters are designed once, then stepped)
// and the offline tools. Cost: O(order^2) flops, no heap, no exceptions. Units: Hz.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/fixed_vector.hpp"
#include "core/status.hpp"

namespace core::dsp {

inline constexpr int kMaxButterworthOrder = 8;
/// ceil(kMaxButterworthOrder / 2).
inline constexpr std::size_t kMaxSections = 4;

/// One second-order section in scipy's layout [b0 b1 b2 1 a1 a2] (a0 normalised to 1).
/// A first-order section has b2 == a2 == 0.
struct Section {
  double b0 = 1.0;
  double b1 = 0.0;
  double b2 = 0.0;
  double a1 = 0.0;
  double a2 = 0.0;
};

/// A cascade of sections, applied first to last.
using Sos = FixedVector<Section, kMaxSections>;

enum class BandType : std::uint8_t { kLowPass = 0, kHighPass = 1 };

/// Designs a digital Butterworth filter of `order` (1..8) with -3 dB point `cutoff_hz`
/// (0 < cutoff_hz < rate_hz / 2). kInvalidArgument (and `out` emptied) for bad parameters.
[[nodiscard]] Status design_butterworth(int order, double cutoff_hz, double rate_hz, BandType band,
                                        Sos& out) noexcept;

/// Gain of the cascade at frequency f_hz (|H(e^jw)|), for checks and docs.
[[nodiscard]] double sos_gain(const Sos& sos, double f_hz, double rate_hz) noexcept;

/// Largest pole radius of the cascade (< 1 for a stable filter); 0 for an empty cascade.
[[nodiscard]] double max_pole_radius(const Sos& sos) noexcept;

}  // namespace core::dsp
