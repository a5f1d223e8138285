#include "hal/linux/monotonic_clock.hpp"

#include <cerrno>
#include <ctime>

namespace hal::linux {
namespace {

std::uint64_t raw_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

}  // namespace

MonotonicClock::MonotonicClock() noexcept : epoch_ns_(raw_ns()) {}

std::uint64_t MonotonicClock::now_us() noexcept {
  return (raw_ns() - epoch_ns_) / 1000U;
}

std::uint64_t MonotonicClock::thread_cpu_us() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000ULL +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1000U;
}

core::Status MonotonicClock::sleep_until(std::uint64_t deadline_us) noexcept {
  const std::uint64_t abs_ns = epoch_ns_ + deadline_us * 1000U;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(abs_ns / 1'000'000'000ULL);
  ts.tv_nsec = static_cast<long>(abs_ns % 1'000'000'000ULL);
  int rc = 0;
  do {
    rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
  } while (rc == EINTR);
  return rc == 0 ? core::Status::kOk : core::Status::kIoError;
}

}  // namespace hal::linux
