#include "hal/sim/recording_sink.hpp"

namespace hal::sim {

core::Status RecordingSink::publish(const core::MarkerFrame& frame) noexcept {
  if (frames_.size() == frames_.capacity()) {
    ++dropped_;
    return core::Status::kFull;
  }
  frames_.push_back(frame);  // within the reservation: no allocation
  return core::Status::kOk;
}

core::Status RecordingStatusOutput::show(const StatusLevels& levels) noexcept {
  const bool same = any_ && levels.heartbeat == last_.heartbeat &&
                    levels.tracking == last_.tracking && levels.fault == last_.fault &&
                    levels.frame_pulse == last_.frame_pulse;
  if (same) {
    return core::Status::kOk;
  }
  any_ = true;
  last_ = levels;
  if (changes_.size() == changes_.capacity()) {
    ++dropped_;
    return core::Status::kFull;
  }
  changes_.push_back(Change{clock_.now_us(), levels});
  return core::Status::kOk;
}

}  // namespace hal::sim
