#include "hal/sim/replay_source.hpp"

namespace hal::sim {

core::Status ReplaySource::poll(core::PointFrame& out) noexcept {
  if (next_ >= frames_.size() || frames_[next_].deliver_at_us > clock_.now_us()) {
    return core::Status::kNoData;
  }
  out = frames_[next_].frame;
  ++next_;
  ++counters_.frames_ok;
  return core::Status::kOk;
}

}  // namespace hal::sim
