// SourceIdLabeler: the simplest labeling there is, trusting the capture system's source ids.
// Each new source id takes the next free marker slot (up to the configured marker count); a
// frame's point with a known id fills its slot as measured, every other slot is missing.
// It is the engine's baseline: no prediction, no ghost rejection, no swap repair.
// Callers: the firmware loop until a model-based engine is configured, tests.
// Cost: O(points x markers) per frame, no heap.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/limits.hpp"
#include "core/status.hpp"
#include "core/types.hpp"

namespace core {

class SourceIdLabeler {
 public:
  /// kInvalidArgument when marker_count is 0 or above kMaxMarkers.
  [[nodiscard]] Status configure(std::size_t marker_count) noexcept;

  /// Labels one frame. Points without a source id, or with an id beyond the slots, are counted
  /// as unassigned.
  void step(const PointFrame& in, MarkerFrame& out) noexcept;

  [[nodiscard]] std::size_t marker_count() const noexcept { return marker_count_; }
  [[nodiscard]] std::size_t slots_used() const noexcept { return slots_used_; }

 private:
  std::size_t marker_count_ = 0;
  std::size_t slots_used_ = 0;
  std::array<std::uint32_t, kMaxMarkers> slot_ids_{};
};

}  // namespace core
