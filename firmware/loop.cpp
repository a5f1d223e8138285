#include "firmware/loop.hpp"

#include <algorithm>

namespace firmware {

Loop::Loop(hal::Clock& clock, hal::FrameSource& source, hal::FrameSink& sink,
           hal::StatusOutput& status, hal::Watchdog& watchdog, FrameProcessor& processor,
           const LoopConfig& config) noexcept
    : clock_(clock),
      source_(source),
      sink_(sink),
      status_(status),
      watchdog_(watchdog),
      processor_(processor),
      config_(config) {}

void Loop::run(std::uint64_t cycles) noexcept {
  std::uint64_t deadline = clock_.now_us() + config_.period_us;
  for (std::uint64_t n = 0; (cycles == 0 || n < cycles) && !stop_.load(std::memory_order_relaxed);
       ++n) {
    (void)clock_.sleep_until(deadline);
    cycle(deadline);
    const std::uint64_t end = clock_.now_us();
    deadline += config_.period_us;
    if (end > deadline) {
      // Missed: skip to the first boundary still ahead; never burst to catch up.
      ++stats_.missed_deadlines;
      const std::uint64_t behind = end - deadline;
      deadline += (behind / config_.period_us + 1) * config_.period_us;
    }
  }
}

void Loop::cycle(std::uint64_t scheduled_us) noexcept {
  const std::uint64_t start = clock_.now_us();
  const std::uint64_t cpu_start = clock_.thread_cpu_us();
  stats_.wake_late_us.add(start > scheduled_us ? start - scheduled_us : 0);
  ++stats_.cycles;

  processed_this_cycle_ = false;
  // Drain the source; of a backlog beyond the bound the newest frames are kept (the output
  // stays current), the older ones are dropped and counted.
  const std::uint32_t cap =
      std::clamp<std::uint32_t>(config_.max_frames_per_cycle, 1U, kMaxFramesPerCycle);
  std::uint32_t oldest = 0;
  std::uint32_t pending = 0;
  while (source_.poll(in_) == core::Status::kOk) {
    ++stats_.frames_in;
    last_input_us_ = start;
    if (stats_.input_lost) {
      stats_.input_lost = false;
    }
    if (have_frame_) {
      if (in_.frame_number <= last_frame_number_) {
        ++stats_.frames_out_of_order;
        continue;
      }
      stats_.frames_missing += in_.frame_number - last_frame_number_ - 1;
    }
    have_frame_ = true;
    last_frame_number_ = in_.frame_number;
    if (pending == cap) {
      oldest = (oldest + 1) % cap;
      --pending;
      ++stats_.frames_dropped_backlog;
    }
    pending_[(oldest + pending) % cap] = in_;
    ++pending;
  }
  for (std::uint32_t k = 0; k < pending; ++k) {
    const bool produced = processor_.process(pending_[(oldest + k) % cap], out_);
    ++stats_.frames_processed;
    processed_this_cycle_ = true;
    if (!produced) {
      continue;  // an output lag still filling: nothing to publish for this frame yet
    }
    ++stats_.frames_published;
    if (sink_.publish(out_) != core::Status::kOk) {
      ++stats_.publish_failures;
    }
  }
  const std::uint64_t after_process = clock_.now_us();
  const std::uint64_t cpu_time = clock_.thread_cpu_us() - cpu_start;
  const std::uint64_t process_time = after_process - start;
  stats_.process_us.add(process_time);
  stats_.process_cpu_us.add(cpu_time);
  if (process_time > config_.budget_process_us) {
    ++stats_.overruns;
    if (cpu_time > config_.budget_process_us) {
      ++stats_.overruns_cpu;
    }
  }

  if (!stats_.input_lost && start - last_input_us_ > config_.input_timeout_us) {
    stats_.input_lost = true;
    ++stats_.input_lost_events;
  }
  update_levels(scheduled_us);
  (void)status_.show(levels_);
  (void)watchdog_.kick();
  stats_.cycle_us.add(clock_.now_us() - start);
  if (observer_ != nullptr) {
    observer_->on_cycle(*this);
  }
}

void Loop::update_levels(std::uint64_t now_us) noexcept {
  const bool healthy = !stats_.input_lost;
  const std::uint64_t phase = now_us / config_.heartbeat_half_period_us;
  levels_.heartbeat = healthy && (phase % 2U == 0U);
  const core::Health h = stats_.input_lost ? core::Health::kLost : out_.health;
  switch (h) {
    case core::Health::kAllMeasured:
      levels_.tracking = true;
      break;
    case core::Health::kSomePredicted:
    case core::Health::kDegraded:
      levels_.tracking = (phase % 2U == 0U);
      break;
    case core::Health::kLost:
      levels_.tracking = false;
      break;
  }
  const hal::SourceCounters in = source_.counters();
  const std::uint64_t faults = stats_.overruns + stats_.missed_deadlines + in.malformed +
                               in.bad_checksum + in.bad_version + in.ring_overflow;
  if (faults != faults_seen_) {
    faults_seen_ = faults;
    last_fault_us_ = now_us;
    fault_ever_ = true;
  }
  const bool recent_fault = fault_ever_ && now_us - last_fault_us_ < config_.fault_hold_us;
  levels_.fault = stats_.input_lost || recent_fault;
  levels_.frame_pulse = processed_this_cycle_;
}

}  // namespace firmware
