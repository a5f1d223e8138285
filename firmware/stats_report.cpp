#include "firmware/stats_report.hpp"

#include <cstdio>

namespace firmware {

core::protocol::StatsMessage make_stats_message(const StatsSnapshot& s,
                                                const hal::SourceCounters& in,
                                                std::uint64_t sink_send_failures,
                                                std::uint64_t uptime_us) noexcept {
  core::protocol::StatsMessage m;
  const LoopStats& l = s.loop;
  m.frame_number = s.last_frame_number;
  m.stamp_us = uptime_us;
  m.cycles = l.cycles;
  m.frames_in = l.frames_in;
  m.frames_processed = l.frames_processed;
  m.frames_dropped_backlog = l.frames_dropped_backlog;
  m.frames_missing = l.frames_missing;
  m.frames_out_of_order = l.frames_out_of_order;
  m.publish_failures = l.publish_failures;
  m.overruns = l.overruns;
  m.missed_deadlines = l.missed_deadlines;
  m.input_lost_events = l.input_lost_events;
  m.input_lost = l.input_lost ? 1U : 0U;
  m.wake_late_p99_us = l.wake_late_us.quantile_upper_bound(0.99);
  m.wake_late_max_us = l.wake_late_us.max();
  m.process_p99_us = l.process_us.quantile_upper_bound(0.99);
  m.process_max_us = l.process_us.max();
  m.source_frames_ok = in.frames_ok;
  m.source_malformed = in.malformed;
  m.source_bad_checksum = in.bad_checksum;
  m.source_bad_version = in.bad_version;
  m.source_rejected_sender = in.rejected_sender;
  m.source_ring_overflow = in.ring_overflow;
  m.sink_send_failures = sink_send_failures;
  return m;
}

std::string format_stats_line(const core::protocol::StatsMessage& m, const LoopStats* loop) {
  char late[96] = "";
  if (loop != nullptr) {
    std::snprintf(late, sizeof late, "late_min=%lluus late_mean=%.1fus late_p50<=%lluus ",
                  static_cast<unsigned long long>(loop->wake_late_us.min()),
                  loop->wake_late_us.mean(),
                  static_cast<unsigned long long>(loop->wake_late_us.quantile_upper_bound(0.5)));
  }
  char cpu[96] = "";
  if (loop != nullptr) {
    std::snprintf(cpu, sizeof cpu, "proc_cpu_p99<=%lluus proc_cpu_max=%lluus overruns_cpu=%llu ",
                  static_cast<unsigned long long>(loop->process_cpu_us.quantile_upper_bound(0.99)),
                  static_cast<unsigned long long>(loop->process_cpu_us.max()),
                  static_cast<unsigned long long>(loop->overruns_cpu));
  }
  char buf[832];
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::snprintf(buf, sizeof buf,
                "gaplessd: up=%.1fs cycles=%llu frames_in=%llu processed=%llu dropped_backlog=%llu "
                "missing=%llu out_of_order=%llu input_lost=%s(%llu events) %slate_p99<=%lluus "
                "late_max=%lluus proc_p99<=%lluus proc_max=%lluus %soverruns=%llu missed=%llu "
                "src_ok=%llu malformed=%llu bad_crc=%llu bad_version=%llu rejected=%llu "
                "ring_overflow=%llu send_fail=%llu publish_fail=%llu last_frame=%llu",
                static_cast<double>(m.stamp_us) / 1e6, u(m.cycles), u(m.frames_in),
                u(m.frames_processed), u(m.frames_dropped_backlog), u(m.frames_missing),
                u(m.frames_out_of_order), m.input_lost != 0U ? "yes" : "no", u(m.input_lost_events),
                late, u(m.wake_late_p99_us), u(m.wake_late_max_us), u(m.process_p99_us),
                u(m.process_max_us), cpu, u(m.overruns), u(m.missed_deadlines),
                u(m.source_frames_ok), u(m.source_malformed), u(m.source_bad_checksum),
                u(m.source_bad_version), u(m.source_rejected_sender), u(m.source_ring_overflow),
                u(m.sink_send_failures), u(m.publish_failures), u(m.frame_number));
  return buf;
}

void format_lateness_status(const LoopStats& loop, char* out, std::size_t size) noexcept {
  if (size == 0) {
    return;
  }
  const core::LogHistogram& h = loop.wake_late_us;
  std::snprintf(out, size, "late p50<=%lluus mean %.0fus max %lluus",
                static_cast<unsigned long long>(h.quantile_upper_bound(0.5)), h.mean(),
                static_cast<unsigned long long>(h.max()));
}

}  // namespace firmware
