// Compile-time capacities of the real-time path. Overflow means drop, count and report, never
// growth. Callers: every fixed-size container of core, hal and firmware.
#pragma once

#include <cstddef>

namespace core {

/// Points accepted in one input frame (labeled, unlabeled and ghosts together).
inline constexpr std::size_t kMaxPoints = 256;
/// Markers the engine tracks and publishes.
inline constexpr std::size_t kMaxMarkers = 128;
/// Longest marker name kept (bytes, without the terminating NUL).
inline constexpr std::size_t kMaxNameLength = 31;

}  // namespace core
