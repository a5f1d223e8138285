// ReplaySource: hands out pre-built frames once the clock has reached their delivery time, as
// a network source would after the frames arrived. Frames are loaded in the configure phase
// (may allocate); poll() never allocates. Callers: loop tests, the simulator.
#pragma once

#include <cstdint>
#include <vector>

#include "hal/clock.hpp"
#include "hal/frame_source.hpp"

namespace hal::sim {

class ReplaySource final : public FrameSource {
 public:
  struct Timed {
    std::uint64_t deliver_at_us = 0;
    core::PointFrame frame;
  };

  explicit ReplaySource(Clock& clock) noexcept : clock_(clock) {}

  /// Configure phase. Frames must be in delivery order.
  void load(std::vector<Timed> frames) {
    frames_ = std::move(frames);
    next_ = 0;
  }

  [[nodiscard]] core::Status poll(core::PointFrame& out) noexcept override;
  [[nodiscard]] SourceCounters counters() const noexcept override { return counters_; }
  [[nodiscard]] bool exhausted() const noexcept { return next_ >= frames_.size(); }
  [[nodiscard]] std::size_t delivered() const noexcept { return next_; }

 private:
  Clock& clock_;
  std::vector<Timed> frames_;
  std::size_t next_ = 0;
  SourceCounters counters_;
};

}  // namespace hal::sim
