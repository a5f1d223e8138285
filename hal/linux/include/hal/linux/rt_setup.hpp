// Real-time setup of the calling thread and process: mlockall(MCL_CURRENT | MCL_FUTURE),
// SCHED_FIFO at a priority, CPU affinity. Each step that is not permitted (not root, no
// CAP_SYS_NICE / CAP_IPC_LOCK, RLIMIT_RTPRIO 0) degrades to a one-line warning; start never
// fails for it. Callers: gaplessd's main, on the loop thread, before arming. Cost: syscalls,
// configure phase only.
#pragma once

#include <string>
#include <vector>

namespace hal::linux {

struct RtConfig {
  bool mlock = true;
  int priority = 0;  // SCHED_FIFO 1..99; 0 = leave the scheduler alone
  int cpu = -1;      // pin to this CPU; -1 = no pinning
};

struct RtResult {
  bool locked = false;
  bool fifo = false;
  bool pinned = false;
  std::vector<std::string> warnings;  // one line each, ready to print
};

[[nodiscard]] RtResult apply_rt(const RtConfig& config);

}  // namespace hal::linux
