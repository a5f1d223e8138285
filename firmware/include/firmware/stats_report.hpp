// Stats reporting for gaplessd: the loop thread publishes a snapshot of its stats after every
// cycle into a seqlock (StatsPublisher, a CycleObserver); the stats thread turns a snapshot plus
// the source's and sink's counters into the wire stats message and one log line. The loop
// thread never prints. Callers: gaplessd's main and its stats thread, tests.
// Cost: publish = one seqlock store per cycle (~100 words); report = formatting, stats thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/protocol/wire.hpp"
#include "firmware/loop.hpp"
#include "firmware/seqlock.hpp"
#include "hal/frame_source.hpp"

namespace firmware {

struct StatsSnapshot {
  LoopStats loop;
  std::uint64_t last_frame_number = 0;
  core::Health health = core::Health::kLost;
};

class StatsPublisher final : public CycleObserver {
 public:
  void on_cycle(const Loop& loop) noexcept override {
    snap_.loop = loop.stats();
    snap_.last_frame_number = loop.last_output().frame_number;
    snap_.health = loop.last_output().health;
    lock_.store(snap_);
  }
  [[nodiscard]] bool load(StatsSnapshot& out) const noexcept { return lock_.load(out); }

 private:
  StatsSnapshot snap_;  // loop thread's staging copy
  Seqlock<StatsSnapshot> lock_;
};

/// The wire stats message of a snapshot.
[[nodiscard]] core::protocol::StatsMessage make_stats_message(const StatsSnapshot& s,
                                                              const hal::SourceCounters& in,
                                                              std::uint64_t sink_send_failures,
                                                              std::uint64_t uptime_us) noexcept;
/// One log line (no newline), e.g. "gaplessd: cycles=... frames_in=... ...". With `loop` (the
/// snapshot the message came from) the wake-up lateness also shows min, mean and the p50 bucket
/// bound, and the processing its CPU time (p99 bucket bound, max) and the overruns whose CPU
/// time exceeded the budget too, none of which the wire message carries:
/// "late_min=3us late_mean=41.2us late_p50<=64us" ... "proc_cpu_p99<=64us proc_cpu_max=90us
/// overruns_cpu=0". Overruns minus overruns_cpu are cycles the thread spent not running.
[[nodiscard]] std::string format_stats_line(const core::protocol::StatsMessage& m,
                                            const LoopStats* loop = nullptr);
/// Wake-up lateness in a few words for the systemd STATUS text, e.g. "late p50<=64us mean 41us
/// max 180us"; at most `size` - 1 characters.
void format_lateness_status(const LoopStats& loop, char* out, std::size_t size) noexcept;

}  // namespace firmware
