// StatusOutput: the box's LEDs (GPIO lines on the Pi, a recorded timeline in the simulator).
// Callers: the firmware loop, once per cycle, with the levels it wants now. Cost: a few syscalls
// at most, and only when a level changes.
#pragma once

#include "core/status.hpp"

namespace hal {

/// Logical levels (true = lit); active-low wiring is the implementation's business.
struct StatusLevels {
  bool heartbeat = false;
  bool tracking = false;
  bool fault = false;
  bool frame_pulse = false;
};

class StatusOutput {
 public:
  StatusOutput() = default;
  StatusOutput(const StatusOutput&) = delete;
  StatusOutput& operator=(const StatusOutput&) = delete;
  virtual ~StatusOutput() = default;

  [[nodiscard]] virtual core::Status show(const StatusLevels& levels) noexcept = 0;
};

}  // namespace hal
