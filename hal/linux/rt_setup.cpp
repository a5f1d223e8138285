#include "hal/linux/rt_setup.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace hal::linux {

RtResult apply_rt(const RtConfig& config) {
  RtResult r;
  if (config.mlock) {
    if (::mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.locked = true;
    } else {
      r.warnings.push_back(std::string("realtime.mlock: mlockall failed (") + std::strerror(errno) +
                           "); running unlocked: page faults may delay cycles (needs "
                           "CAP_IPC_LOCK or LimitMEMLOCK=infinity)");
    }
  }
  if (config.priority > 0) {
    sched_param sp{};
    sp.sched_priority = config.priority;
    const int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp);
    if (rc == 0) {
      r.fifo = true;
    } else {
      r.warnings.push_back("realtime.priority: SCHED_FIFO " + std::to_string(config.priority) +
                           " refused (" + std::strerror(rc) +
                           "); running SCHED_OTHER (needs CAP_SYS_NICE or LimitRTPRIO)");
    }
  }
  if (config.cpu >= 0) {
    const long ncpu = ::sysconf(_SC_NPROCESSORS_CONF);
    cpu_set_t set;
    CPU_ZERO(&set);
    if (config.cpu >= CPU_SETSIZE || (ncpu > 0 && config.cpu >= ncpu)) {
      r.warnings.push_back("realtime.cpu: CPU " + std::to_string(config.cpu) + " does not exist (" +
                           std::to_string(ncpu) + " CPUs); not pinned");
    } else {
      CPU_SET(static_cast<std::size_t>(config.cpu), &set);
      const int rc = ::pthread_setaffinity_np(::pthread_self(), sizeof set, &set);
      if (rc == 0) {
        r.pinned = true;
      } else {
        r.warnings.push_back("realtime.cpu: pinning to CPU " + std::to_string(config.cpu) +
                             " refused (" + std::strerror(rc) + "); not pinned");
      }
    }
  }
  return r;
}

}  // namespace hal::linux
