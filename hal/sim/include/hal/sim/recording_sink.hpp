// RecordingSink: keeps every published frame for scoring, in storage reserved up front (configure
// phase); beyond the reservation frames are dropped and counted, never grown into.
// RecordingStatusOutput: the LED timeline as a list of level changes with their times.
// CountingWatchdog: counts ready/kick/status calls.
// Callers: loop tests, the simulator, `gapless demo`.
#pragma once

#include <cstdint>
#include <vector>

#include "hal/clock.hpp"
#include "hal/frame_sink.hpp"
#include "hal/status_output.hpp"
#include "hal/watchdog.hpp"

namespace hal::sim {

class RecordingSink final : public FrameSink {
 public:
  explicit RecordingSink(std::size_t capacity) { frames_.reserve(capacity); }

  [[nodiscard]] core::Status publish(const core::MarkerFrame& frame) noexcept override;
  [[nodiscard]] const std::vector<core::MarkerFrame>& frames() const noexcept { return frames_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  std::vector<core::MarkerFrame> frames_;
  std::uint64_t dropped_ = 0;
};

class RecordingStatusOutput final : public StatusOutput {
 public:
  struct Change {
    std::uint64_t t_us = 0;
    StatusLevels levels;
  };

  RecordingStatusOutput(Clock& clock, std::size_t capacity) : clock_(clock) {
    changes_.reserve(capacity);
  }

  [[nodiscard]] core::Status show(const StatusLevels& levels) noexcept override;
  [[nodiscard]] const std::vector<Change>& changes() const noexcept { return changes_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }

 private:
  Clock& clock_;
  std::vector<Change> changes_;
  StatusLevels last_{};
  bool any_ = false;
  std::uint64_t dropped_ = 0;
};

class CountingWatchdog final : public Watchdog {
 public:
  [[nodiscard]] core::Status ready() noexcept override {
    ++readies_;
    return core::Status::kOk;
  }
  [[nodiscard]] core::Status kick() noexcept override {
    ++kicks_;
    return core::Status::kOk;
  }
  [[nodiscard]] core::Status status(const char* /*text*/) noexcept override {
    ++statuses_;
    return core::Status::kOk;
  }
  [[nodiscard]] std::uint64_t readies() const noexcept { return readies_; }
  [[nodiscard]] std::uint64_t kicks() const noexcept { return kicks_; }
  [[nodiscard]] std::uint64_t statuses() const noexcept { return statuses_; }

 private:
  std::uint64_t readies_ = 0;
  std::uint64_t kicks_ = 0;
  std::uint64_t statuses_ = 0;
};

}  // namespace hal::sim
