// gaplessd: the box's daemon. Composition root: reads and validates the config, builds the
// Linux HAL objects and the loop once (statics), starts the input reader thread and the stats
// thread, applies the real-time setup to the loop thread (this one), tells systemd READY=1 and
// runs the 200 Hz loop until SIGTERM/SIGINT. The frame processor is the model-based engine
// (firmware::EngineProcessor, output lag_frames late) when the config names a model file, read
// and checked at start, else the source-id labeler. `--check-config` validates (the model file
// too) and exits 0/1; `--self-test N` runs N cycles with no input and prints the loop statistics.
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "core/protocol/wire.hpp"
#include "firmware/config.hpp"
#include "firmware/engine_processor.hpp"
#include "firmware/loop.hpp"
#include "firmware/model_file.hpp"
#include "firmware/source_id_processor.hpp"
#include "firmware/stats_report.hpp"
#include "hal/linux/gpiod_status_output.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/linux/rt_setup.hpp"
#include "hal/linux/sd_notify_watchdog.hpp"
#include "hal/linux/serial_frame_source.hpp"
#include "hal/linux/udp_frame_sink.hpp"
#include "hal/linux/udp_frame_source.hpp"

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

void usage(std::FILE* f) {
  std::fputs(
      "usage: gaplessd --config FILE [--check-config]\n"
      "       gaplessd --self-test CYCLES\n"
      "       gaplessd --version | --help\n"
      "  --config FILE   run with this TOML configuration (see gaplessd.example.toml)\n"
      "  --check-config  validate FILE, print every problem, exit 0 (valid) or 1\n"
      "  --self-test N   run N cycles of the 200 Hz loop on the monotonic clock with no input\n"
      "                  and print the loop statistics\n",
      f);
}

std::atomic<firmware::Loop*> g_loop{nullptr};
std::atomic<bool> g_stop{false};

extern "C" void on_signal(int /*sig*/) {
  g_stop.store(true);
  if (firmware::Loop* l = g_loop.load()) {
    l->request_stop();
  }
}

/// The marker model named in the config, read and checked at start (also by --check-config):
/// a bad file stops the daemon with file, line and field. nullptr when none is configured.
const core::engine::MarkerModel* load_model(const firmware::DaemonConfig& cfg, std::string& error) {
  static core::engine::MarkerModel model;  // large: a static, never on the stack
  if (cfg.model_path.empty()) {
    return nullptr;
  }
  if (!firmware::read_model_file(cfg.model_path, model, error)) {
    error = cfg.path + ": model: " + error;
    return nullptr;
  }
  return &model;
}

/// The processor: the model-based engine when the config names a model, else the source-id
/// labeler (slot k = the k-th source id seen).
firmware::FrameProcessor* make_processor(const firmware::DaemonConfig& cfg,
                                         const core::engine::MarkerModel* model,
                                         std::string& error) {
  if (model != nullptr) {
    static firmware::EngineProcessor engine;  // ~1.7 MB: a static
    core::engine::EngineConfig ec;
    ec.rate_hz = static_cast<float>(cfg.rate_hz);
    ec.scratch_step_work = cfg.scratch_step_work;
    if (engine.configure(*model, ec, static_cast<int>(cfg.lag_frames)) != core::Status::kOk) {
      error = cfg.path + ": model: the engine rejected '" + cfg.model_path + "' with lag_frames " +
              std::to_string(cfg.lag_frames);
      return nullptr;
    }
    return &engine;
  }
  static firmware::SourceIdProcessor processor;
  if (processor.configure(cfg.markers) != core::Status::kOk) {
    error = cfg.path + ": markers: expected 1.." + std::to_string(core::kMaxMarkers);
    return nullptr;
  }
  return &processor;
}

/// Marker names for the names message: the config's `names`, else the model's markers.
std::vector<core::protocol::MarkerName> stream_names(const firmware::DaemonConfig& cfg,
                                                     const core::engine::MarkerModel* model) {
  std::vector<core::protocol::MarkerName> names;
  for (const std::string& n : cfg.names) {
    names.push_back(core::protocol::make_marker_name(n.c_str()));
  }
  if (names.empty() && model != nullptr) {
    for (std::size_t i = 0; i < model->marker_count; ++i) {
      names.push_back(
          core::protocol::make_marker_name(firmware::model_marker_name(*model, i).c_str()));
    }
  }
  return names;
}

/// Runs `fn` on a new thread with SIGTERM/SIGINT blocked, so only the loop thread handles them.
template <typename Fn>
std::thread spawn_unsignalled(Fn fn) {
  sigset_t block;
  sigset_t old;
  sigemptyset(&block);
  sigaddset(&block, SIGTERM);
  sigaddset(&block, SIGINT);
  pthread_sigmask(SIG_BLOCK, &block, &old);
  std::thread t(std::move(fn));
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return t;
}

int self_test(long cycles) {
  static hal::linux::MonotonicClock clock;
  static SilentSource source;
  static DiscardSink sink;
  static hal::linux::GpiodStatusOutput leds;  // no lines configured: dark
  static hal::linux::SdNotifyWatchdog watchdog(clock);
  static firmware::SourceIdProcessor processor;
  if (processor.configure(1) != core::Status::kOk) {
    return 1;
  }
  static firmware::Loop loop(clock, source, sink, leds, watchdog, processor, {});
  (void)watchdog.ready();
  loop.run(static_cast<std::uint64_t>(cycles));
  const firmware::LoopStats& s = loop.stats();
  std::printf(
      "gaplessd self-test: cycles=%llu missed_deadlines=%llu overruns=%llu overruns_cpu=%llu "
      "input_lost=%s "
      "wake_late_min=%lluus wake_late_mean=%.1fus wake_late_p50<=%lluus wake_late_p99<=%lluus "
      "wake_late_max=%lluus\n",
      static_cast<unsigned long long>(s.cycles),
      static_cast<unsigned long long>(s.missed_deadlines),
      static_cast<unsigned long long>(s.overruns), static_cast<unsigned long long>(s.overruns_cpu),
      s.input_lost ? "yes" : "no", static_cast<unsigned long long>(s.wake_late_us.min()),
      s.wake_late_us.mean(),
      static_cast<unsigned long long>(s.wake_late_us.quantile_upper_bound(0.5)),
      static_cast<unsigned long long>(s.wake_late_us.quantile_upper_bound(0.99)),
      static_cast<unsigned long long>(s.wake_late_us.max()));
  return 0;
}

int run(const firmware::DaemonConfig& cfg, const core::engine::MarkerModel* model) {
  std::string error;
  static hal::linux::MonotonicClock clock;
  static hal::linux::UdpFrameSource udp_in;
  static hal::linux::SerialFrameSource serial_in;
  hal::linux::ReaderFrameSource* source = nullptr;
  if (cfg.input == firmware::InputKind::kUdp) {
    if (udp_in.open(cfg.udp_in, error) != core::Status::kOk) {
      std::fprintf(stderr, "gaplessd: %s: input.%s\n", cfg.path.c_str(), error.c_str());
      return 1;
    }
    source = &udp_in;
  } else {
    if (serial_in.open(cfg.serial_in, error) != core::Status::kOk) {
      std::fprintf(stderr, "gaplessd: %s: input.%s\n", cfg.path.c_str(), error.c_str());
      return 1;
    }
    source = &serial_in;
  }
  static hal::linux::UdpFrameSink sink;
  if (sink.open(cfg.udp_out, error) != core::Status::kOk) {
    std::fprintf(stderr, "gaplessd: %s: output.%s\n", cfg.path.c_str(), error.c_str());
    return 1;
  }
  static hal::linux::GpiodStatusOutput leds;
  if (leds.open(cfg.gpio, error) != core::Status::kOk) {
    std::fprintf(stderr, "gaplessd: %s: %s\n", cfg.path.c_str(), error.c_str());
    return 1;
  }
  static hal::linux::SdNotifyWatchdog watchdog(clock);
  firmware::FrameProcessor* processor = make_processor(cfg, model, error);
  if (processor == nullptr) {
    std::fprintf(stderr, "gaplessd: %s\n", error.c_str());
    return 1;
  }
  firmware::LoopConfig lc;
  lc.period_us = static_cast<std::uint64_t>(std::llround(1e6 / cfg.rate_hz));
  lc.max_frames_per_cycle = cfg.max_frames_per_cycle;
  lc.input_timeout_us = std::uint64_t{cfg.input_timeout_ms} * 1000U;
  lc.budget_process_us = lc.period_us * 2U / 5U;  // 40% of the period for processing
  static firmware::Loop loop(clock, *source, sink, leds, watchdog, *processor, lc);
  static firmware::StatsPublisher publisher;
  loop.set_observer(&publisher);

  const std::vector<core::protocol::MarkerName> names = stream_names(cfg, model);

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  g_loop.store(&loop);

  // Threads (configure phase: creating them allocates), then the RT setup of this thread, so
  // that the helper threads do not inherit SCHED_FIFO.
  core::Status started = core::Status::kOk;
  {
    sigset_t block;
    sigset_t old;
    sigemptyset(&block);
    sigaddset(&block, SIGTERM);
    sigaddset(&block, SIGINT);
    pthread_sigmask(SIG_BLOCK, &block, &old);
    started = source->start();
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
  }
  if (started != core::Status::kOk) {
    std::fprintf(stderr, "gaplessd: cannot start the input reader thread\n");
    return 1;
  }
  const auto interval_us = static_cast<std::uint64_t>(cfg.stats_interval_s * 1e6);
  std::thread stats = spawn_unsignalled([&] {
    std::uint64_t next = clock.now_us() + interval_us;
    std::uint64_t names_next = 0;
    firmware::StatsSnapshot snap;
    while (!g_stop.load()) {
      (void)clock.sleep_until(std::min(next, clock.now_us() + 50'000));
      const std::uint64_t now = clock.now_us();
      if (!names.empty() && now >= names_next) {
        (void)sink.publish_names(names.data(), names.size());  // for late listeners, every 1 s
        names_next = now + 1'000'000;
      }
      if (now < next) {
        continue;
      }
      next += interval_us;
      if (!publisher.load(snap)) {
        continue;
      }
      const core::protocol::StatsMessage m =
          firmware::make_stats_message(snap, source->counters(), sink.send_failures(), now);
      (void)sink.publish_stats(m);
      const std::string line = firmware::format_stats_line(m, &snap.loop);
      std::fprintf(stderr, "%s\n", line.c_str());
      char late[64];
      firmware::format_lateness_status(snap.loop, late, sizeof late);
      char status[120];
      std::snprintf(status, sizeof status, "frames %llu, %s, missed deadlines %llu, %s",
                    static_cast<unsigned long long>(m.frames_processed),
                    m.input_lost != 0U ? "input lost" : "input ok",
                    static_cast<unsigned long long>(m.missed_deadlines), late);
      (void)watchdog.status(status);
    }
  });

  const hal::linux::RtResult rt = hal::linux::apply_rt(cfg.realtime);
  for (const std::string& w : rt.warnings) {
    std::fprintf(stderr, "gaplessd: warning: %s\n", w.c_str());
  }
  std::fprintf(
      stderr,
      "gaplessd: running at %.1f Hz, input %s, output %s:%u, mlock %s, SCHED_FIFO %s, "
      "cpu %s\n",
      cfg.rate_hz,
      cfg.input == firmware::InputKind::kUdp
          ? ("udp " + cfg.udp_in.bind_address + ":" + std::to_string(udp_in.local_port())).c_str()
          : ("serial " + cfg.serial_in.device).c_str(),
      cfg.udp_out.host.c_str(), static_cast<unsigned>(cfg.udp_out.port), rt.locked ? "yes" : "no",
      rt.fifo ? std::to_string(cfg.realtime.priority).c_str() : "no",
      rt.pinned ? std::to_string(cfg.realtime.cpu).c_str() : "any");
  if (model != nullptr) {
    std::fprintf(stderr,
                 "gaplessd: engine: model %s (%zu markers, %zu clusters, %zu constraints), "
                 "lag %u frames (output %.1f ms late)\n",
                 cfg.model_path.c_str(), model->marker_count, model->clusters.size(),
                 model->constraints.size(), static_cast<unsigned>(cfg.lag_frames),
                 1e3 * static_cast<double>(cfg.lag_frames) / cfg.rate_hz);
  } else {
    std::fprintf(stderr, "gaplessd: no model configured: source-id labeler, %u marker slots\n",
                 static_cast<unsigned>(cfg.markers));
  }
  (void)watchdog.ready();
  (void)watchdog.status("running");

  if (!g_stop.load()) {
    loop.run(0);  // until a signal
  }

  g_stop.store(true);
  stats.join();
  source->stop();
  leds.close();  // lines released, LEDs dark
  firmware::StatsSnapshot last;
  if (publisher.load(last)) {
    const core::protocol::StatsMessage m = firmware::make_stats_message(
        last, source->counters(), sink.send_failures(), clock.now_us());
    std::fprintf(stderr, "%s\ngaplessd: stopped\n",
                 firmware::format_stats_line(m, &last.loop).c_str());
  }
  g_loop.store(nullptr);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  long self_test_cycles = -1;
  const char* config_path = nullptr;
  bool check_only = false;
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
      self_test_cycles = std::strtol(argv[++i], &end, 10);
      if (end == nullptr || *end != '\0' || self_test_cycles <= 0) {
        std::fprintf(stderr, "gaplessd: --self-test: expected a positive cycle count, got '%s'\n",
                     argv[i]);
        return 2;
      }
      continue;
    }
    if (std::strcmp(argv[i], "--config") == 0 && i + 1 < argc) {
      config_path = argv[++i];
      continue;
    }
    if (std::strcmp(argv[i], "--check-config") == 0) {
      check_only = true;
      continue;
    }
    std::fprintf(stderr, "gaplessd: unknown argument '%s'\n", argv[i]);
    usage(stderr);
    return 2;
  }
  if (self_test_cycles > 0) {
    return self_test(self_test_cycles);
  }
  if (config_path == nullptr) {
    std::fputs("gaplessd: --config FILE is required (or --self-test N)\n", stderr);
    usage(stderr);
    return 2;
  }
  const firmware::ConfigResult cr = firmware::load_config(config_path);
  for (const std::string& e : cr.errors) {
    std::fprintf(stderr, "%s\n", e.c_str());
  }
  if (!cr.ok()) {
    std::fprintf(stderr, "gaplessd: %s: %zu error(s)\n", config_path, cr.errors.size());
    return 1;
  }
  std::string model_error;
  const core::engine::MarkerModel* model = load_model(cr.config, model_error);
  if (!cr.config.model_path.empty() && model == nullptr) {
    std::fprintf(stderr, "%s\ngaplessd: %s: 1 error(s)\n", model_error.c_str(), config_path);
    return 1;
  }
  if (check_only) {
    std::printf("%s: ok\n", config_path);
    return 0;
  }
  return run(cr.config, model);
}
