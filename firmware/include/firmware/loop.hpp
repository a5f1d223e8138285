// Loop: gaplessd's fixed-rate cycle. One thread; absolute deadlines (deadline += period); each
// cycle gets its scheduled time, drains the source and keeps the newest max_frames_per_cycle
// frames (older backlog is dropped and counted), runs the processor on each, publishes what it
// produced, drives the LEDs and kicks the watchdog. Measures everything, prints nothing. A missed
// deadline is counted and the schedule resynchronised to the next period boundary, never caught up
// by bursting. Callers: gaplessd's main (Linux HAL), the host simulator and loop tests (sim HAL).
// Cost: bounded by max_frames_per_cycle x processor cost; no heap after construction.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

#include "core/histogram.hpp"
#include "core/types.hpp"
#include "hal/clock.hpp"
#include "hal/frame_sink.hpp"
#include "hal/frame_source.hpp"
#include "hal/status_output.hpp"
#include "hal/watchdog.hpp"

namespace firmware {

/// What the loop runs on each frame: the engine (EngineProcessor), or a simpler labeler.
class FrameProcessor {
 public:
  FrameProcessor() = default;
  FrameProcessor(const FrameProcessor&) = delete;
  FrameProcessor& operator=(const FrameProcessor&) = delete;
  virtual ~FrameProcessor() = default;
  /// One input frame. Returns true when `out` holds a frame to publish; a processor with an
  /// output lag returns false until its window is full (the loop then publishes nothing).
  virtual bool process(const core::PointFrame& in, core::MarkerFrame& out) noexcept = 0;
};

class Loop;

/// Called by the loop thread at the end of every cycle (e.g. to publish a stats snapshot for
/// another thread). Must be bounded and must not block or allocate.
class CycleObserver {
 public:
  CycleObserver() = default;
  CycleObserver(const CycleObserver&) = delete;
  CycleObserver& operator=(const CycleObserver&) = delete;
  virtual ~CycleObserver() = default;
  virtual void on_cycle(const Loop& loop) noexcept = 0;
};

/// Largest backlog bound (frames processed per cycle) the loop holds room for.
inline constexpr std::uint32_t kMaxFramesPerCycle = 16;

struct LoopConfig {
  std::uint64_t period_us = 5000;            // 200 Hz
  std::uint32_t max_frames_per_cycle = 4;    // 1..kMaxFramesPerCycle; the newest are kept
  std::uint64_t input_timeout_us = 250'000;  // silence longer than this = input lost
  std::uint64_t heartbeat_half_period_us = 250'000;
  std::uint64_t budget_process_us = 2000;   // per cycle, all frames together
  std::uint64_t fault_hold_us = 1'000'000;  // fault LED stays lit this long after an event
  // Fault events: overruns, missed deadlines, and the source's malformed / bad-checksum /
  // bad-version / ring-overflow counters increasing (bad input recently seen).
};

struct LoopStats {
  std::uint64_t cycles = 0;
  std::uint64_t frames_in = 0;
  std::uint64_t frames_processed = 0;
  std::uint64_t frames_published = 0;        // processor outputs handed to the sink (lag: N fewer)
  std::uint64_t frames_dropped_backlog = 0;  // beyond max_frames_per_cycle
  std::uint64_t frames_missing = 0;          // gaps in the frame numbers
  std::uint64_t frames_out_of_order = 0;
  std::uint64_t publish_failures = 0;
  std::uint64_t overruns = 0;          // processing exceeded its budget (wall time)
  std::uint64_t overruns_cpu = 0;      // ... and its CPU time did too (the work itself was slow;
                                       // overruns - overruns_cpu: the thread was not running)
  std::uint64_t missed_deadlines = 0;  // a cycle ended after the next deadline
  std::uint64_t input_lost_events = 0;
  bool input_lost = true;  // until the first frame arrives
  core::LogHistogram wake_late_us;
  core::LogHistogram process_us;      // wall time of the processing per cycle
  core::LogHistogram process_cpu_us;  // the loop thread's CPU time in that processing
  core::LogHistogram cycle_us;
};

class Loop {
 public:
  Loop(hal::Clock& clock, hal::FrameSource& source, hal::FrameSink& sink, hal::StatusOutput& status,
       hal::Watchdog& watchdog, FrameProcessor& processor, const LoopConfig& config) noexcept;

  /// Runs `cycles` cycles (0 = until request_stop), sleeping to each absolute deadline.
  void run(std::uint64_t cycles) noexcept;
  /// One cycle at its scheduled time (exposed for tests).
  void cycle(std::uint64_t scheduled_us) noexcept;
  /// Safe from another thread or a signal handler.
  void request_stop() noexcept { stop_.store(true, std::memory_order_relaxed); }
  /// Configure phase; nullptr = none.
  void set_observer(CycleObserver* observer) noexcept { observer_ = observer; }

  [[nodiscard]] const LoopStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const hal::StatusLevels& levels() const noexcept { return levels_; }
  [[nodiscard]] const core::MarkerFrame& last_output() const noexcept { return out_; }

 private:
  void update_levels(std::uint64_t now_us) noexcept;

  hal::Clock& clock_;
  hal::FrameSource& source_;
  hal::FrameSink& sink_;
  hal::StatusOutput& status_;
  hal::Watchdog& watchdog_;
  FrameProcessor& processor_;
  LoopConfig config_;
  LoopStats stats_;
  hal::StatusLevels levels_;
  core::PointFrame in_;
  std::array<core::PointFrame, kMaxFramesPerCycle> pending_{};  // this cycle's frames (ring)
  core::MarkerFrame out_;
  std::uint64_t last_frame_number_ = 0;
  std::uint64_t last_input_us_ = 0;
  std::uint64_t last_fault_us_ = 0;
  std::uint64_t faults_seen_ = 0;  // overruns + missed deadlines + bad input at the last cycle
  CycleObserver* observer_ = nullptr;
  bool fault_ever_ = false;
  bool have_frame_ = false;
  bool processed_this_cycle_ = false;
  // Written by request_stop() from a signal handler or another thread: only a lock-free atomic
  // is async-signal-safe to store to (a volatile bool is neither atomic nor ordered).
  std::atomic<bool> stop_{false};
  static_assert(std::atomic<bool>::is_always_lock_free, "request_stop() runs in a signal handler");
};

}  // namespace firmware
