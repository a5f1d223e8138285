// Test helper: checks that a recording read back from written C3D bytes equals the original
// (names, rate, first frame, every sample's state and coordinates, measured samples' camera mask
// and residual to the written SCALE's resolution). Counts mismatches per kind so that a failure
// says what differs without one assertion per sample. Callers: the C3D tests only.
#pragma once

#include <bit>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "host_sim/recording.hpp"

namespace c3d_test {

// |POINT:SCALE| of bytes written by write_c3d (Intel: header float at byte 12).
inline float written_scale(const std::vector<std::uint8_t>& bytes) {
  REQUIRE(bytes.size() >= 512);
  const std::uint32_t bits = std::uint32_t{bytes[12]} | (std::uint32_t{bytes[13]} << 8) |
                             (std::uint32_t{bytes[14]} << 16) | (std::uint32_t{bytes[15]} << 24);
  return std::fabs(std::bit_cast<float>(bits));
}

inline void require_round_trip(const host_sim::Recording& a, const host_sim::Recording& b,
                               const std::vector<std::uint8_t>& bytes) {
  using host_sim::SampleState;
  const float s = written_scale(bytes);
  CHECK(s > 0.0F);
  CHECK(s != 1.0F);
  REQUIRE(b.names == a.names);
  REQUIRE(b.frame_count() == a.frame_count());
  REQUIRE(b.marker_count() == a.marker_count());
  CHECK(b.first_frame == a.first_frame);
  CHECK(b.rate_hz == Approx(a.rate_hz).epsilon(1e-6));
  CHECK(b.units_original == "mm");
  std::size_t state_diff = 0;
  std::size_t xyz_diff = 0;
  std::size_t mask_diff = 0;
  std::size_t residual_diff = 0;
  for (std::size_t i = 0; i < a.states.size(); ++i) {
    if (a.states[i] != b.states[i]) {
      ++state_diff;
      continue;
    }
    if (a.states[i] == SampleState::kMissing) {
      continue;
    }
    for (std::size_t k = 0; k < 3; ++k) {
      const float x = a.xyz_mm[3 * i + k];
      const float y = b.xyz_mm[3 * i + k];
      if (std::fabs(x - y) > 1e-6F * std::max(1.0F, std::fabs(x))) {
        ++xyz_diff;
      }
    }
    if (a.states[i] == SampleState::kMeasured) {
      if ((a.camera_mask[i] & 0x7F) != b.camera_mask[i]) {
        ++mask_diff;
      }
      const float r = a.residual_mm[i];
      const float back = b.residual_mm[i];
      // Quantised to s; a residual below s/2 (or none) is stored as the smallest code, 1.
      const bool ok = (r >= 0.5F * s && std::fabs(back - r) <= 0.5F * s * 1.0001F) ||
                      (!(r >= 0.5F * s) && std::fabs(back - s) <= 1e-6F * s);
      if (!ok) {
        ++residual_diff;
      }
    }
  }
  CHECK(state_diff == 0);
  CHECK(xyz_diff == 0);
  CHECK(mask_diff == 0);
  CHECK(residual_diff == 0);
}

}  // namespace c3d_test
