// FrameSource: where input frames come from (UDP, serial, a replayed recording).
// Callers: the firmware loop, polling. Implementations validate whole frames on their own
// thread and hand them over through a fixed ring; poll() never blocks. Units: mm, µs.
#pragma once

#include <cstdint>

#include "core/status.hpp"
#include "core/types.hpp"

namespace hal {

/// Input problems a source has seen, by reason. Monotonic counters, read by the stats thread.
struct SourceCounters {
  std::uint64_t frames_ok = 0;
  std::uint64_t malformed = 0;     // bad length or framing
  std::uint64_t bad_checksum = 0;  // CRC mismatch
  std::uint64_t bad_version = 0;   // unsupported protocol version
  std::uint64_t rejected_sender = 0;
  std::uint64_t ring_overflow = 0;  // the loop fell behind; the frame was dropped
};

class FrameSource {
 public:
  FrameSource() = default;
  FrameSource(const FrameSource&) = delete;
  FrameSource& operator=(const FrameSource&) = delete;
  virtual ~FrameSource() = default;

  /// Next complete frame if one is ready; kNoData otherwise. Never blocks.
  [[nodiscard]] virtual core::Status poll(core::PointFrame& out) noexcept = 0;
  /// Snapshot of the counters (may lag the reader thread slightly).
  [[nodiscard]] virtual SourceCounters counters() const noexcept = 0;
};

}  // namespace hal
