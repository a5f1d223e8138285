// FrameSink: where cleaned marker frames go (UDP, a recording in the simulator).
// Callers: the firmware loop, once per processed frame. Never blocks: a full output is
// reported (kFull) and counted by the caller.
#pragma once

#include "core/status.hpp"
#include "core/types.hpp"

namespace hal {

class FrameSink {
 public:
  FrameSink() = default;
  FrameSink(const FrameSink&) = delete;
  FrameSink& operator=(const FrameSink&) = delete;
  virtual ~FrameSink() = default;

  [[nodiscard]] virtual core::Status publish(const core::MarkerFrame& frame) noexcept = 0;
};

}  // namespace hal
