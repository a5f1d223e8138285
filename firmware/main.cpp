// gaplessd: the box's daemon. Composition root: builds the Linux HAL objects and the loop once,
// then runs. This first version has no network or serial input yet (see docs/ROADMAP.md);
// `--self-test N` runs N cycles of the real loop on the real clock and prints its stats.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "core/source_id_labeler.hpp"
#include "firmware/loop.hpp"
#include "hal/linux/gpiod_status_output.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/sd_notify_watchdog.hpp"

namespace {

class SilentSource final : public hal::FrameSource {
 public:
  [[nodiscard]] core::Status poll(core::PointFrame& /*out*/) noexcept override {
    return core::Status::kNoData;
  }
  [[nodiscard]] hal::SourceCounters counters() const noexcept override { return {}; }
};

class DiscardSink final : public hal::FrameSink {
 public:
  [[nodiscard]] core::Status publish(const core::MarkerFrame& /*frame*/) noexcept override {
    return core::Status::kOk;
  }
};

class LabelerProcessor final : public firmware::FrameProcessor {
 public:
  explicit LabelerProcessor(core::SourceIdLabeler& labeler) : labeler_(labeler) {}
  void process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
    labeler_.step(in, out);
  }

 private:
  core::SourceIdLabeler& labeler_;
};

void usage(std::FILE* f) {
  std::fputs(
      "usage: gaplessd [--self-test CYCLES] [--version] [--help]\n"
      "  --self-test N  run N cycles of the 200 Hz loop on the monotonic clock with no input\n"
      "                 and print the loop statistics\n",
      f);
}

}  // namespace

int main(int argc, char** argv) {
  long self_test = -1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--version") == 0) {
      std::puts("gaplessd 0.1.0");
      return 0;
    }
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      usage(stdout);
      return 0;
    }
    if (std::strcmp(argv[i], "--self-test") == 0 && i + 1 < argc) {
      char* end = nullptr;
      self_test = std::strtol(argv[++i], &end, 10);
      if (end == nullptr || *end != '\0' || self_test <= 0) {
        std::fprintf(stderr, "gaplessd: --self-test: expected a positive cycle count, got '%s'\n",
                     argv[i]);
        return 2;
      }
      continue;
    }
    std::fprintf(stderr, "gaplessd: unknown argument '%s'\n", argv[i]);
    usage(stderr);
    return 2;
  }
  if (self_test < 0) {
    std::fputs("gaplessd: no input is configured in this build; use --self-test N\n", stderr);
    return 2;
  }

  static hal::linux::MonotonicClock clock;
  static SilentSource source;
  static DiscardSink sink;
  static hal::linux::GpiodStatusOutput leds;  // no lines configured: dark
  static hal::linux::SdNotifyWatchdog watchdog(clock);
  static core::SourceIdLabeler labeler;
  if (labeler.configure(1) != core::Status::kOk) {
    return 1;
  }
  static LabelerProcessor processor(labeler);
  static firmware::Loop loop(clock, source, sink, leds, watchdog, processor, {});
  (void)watchdog.ready();
  loop.run(static_cast<std::uint64_t>(self_test));
  const firmware::LoopStats& s = loop.stats();
  std::printf(
      "gaplessd self-test: cycles=%llu missed_deadlines=%llu overruns=%llu input_lost=%s "
      "wake_late_p99<=%lluus wake_late_max=%lluus\n",
      static_cast<unsigned long long>(s.cycles),
      static_cast<unsigned long long>(s.missed_deadlines),
      static_cast<unsigned long long>(s.overruns), s.input_lost ? "yes" : "no",
      static_cast<unsigned long long>(s.wake_late_us.quantile_upper_bound(0.99)),
      static_cast<unsigned long long>(s.wake_late_us.max()));
  return 0;
}
