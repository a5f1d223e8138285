// bench_engine: cost of core::engine::Engine::step per frame, for 8/32/64/128 markers with
// 0/16/64 ghost points per frame (typical scene), the same without source ids, and two
// adversarial cases (every point inside one gate; see scenes.hpp). Each benchmark configures a
// fresh engine, steps kWarmupFrames frames untimed, then times every step on its own
// (steady_clock around step() only; building the frame is not timed) and reports per step:
// mean_us, p50_us, p99_us, max_us (counters), the mean input points per frame (points), the
// share of output samples that are measured (measured_share: the engine did follow the scene)
// identification-from-scratch runs per frame (scratch_share), and the time of the very first
// step after configure (first_us: nothing tracked yet; part of the untimed warm-up); and the
// thread's CPU time per step (cpu_mean_us, cpu_p99_us: without the time spent preempted;
// cpu_clock_us is what the clock calls add to each such sample). The
// benchmark's own time column is the mean (manual time). Frames continue the scene's motion, never
// repeat. Not a test: nothing is asserted. Results: docs/ENGINE_COST.md
// (scripts/measure-engine-cost). The lagged_step cases time LaggedEngine::step at lag 50 (the
// engine's step plus the lag's label corrections and gap closures) on the typical scene;
// results: docs/ENGINE.md, "Lag N". Usage: bench_engine [google benchmark flags];
// GAPLESS_BENCH_FRAMES=N overrides the timed frames of the typical cases (default 10000;
// adversarial cases use a fifth of it).
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "core/engine/engine.hpp"
#include "core/engine/lagged_engine.hpp"
#include "scenes.hpp"

namespace {

using bench_engine::Case;

/// CPU time of this thread: unlike the wall time it does not count time the step spent
/// preempted by other processes (this machine is shared).
std::int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

std::size_t timed_frames(const Case& c) {
  std::size_t n = 10000;
  if (const char* env = std::getenv("GAPLESS_BENCH_FRAMES")) {
    n = static_cast<std::size_t>(std::max(100L, std::strtol(env, nullptr, 10)));
  }
  return c.kind == "packed" || c.kind == "mismatch" ? std::max<std::size_t>(100, n / 5) : n;
}

void run_case(benchmark::State& state, const Case& c) {
  const host_sim::SyntheticScene scene(bench_engine::input_options(c));
  auto lagged = std::make_unique<core::engine::LaggedEngine>();
  auto plain = std::make_unique<core::engine::Engine>();
  const core::Status configured =
      c.lag > 0 ? lagged->configure(bench_engine::model_for(c), core::engine::EngineConfig{}, c.lag)
                : plain->configure(bench_engine::model_for(c), core::engine::EngineConfig{});
  if (configured != core::Status::kOk) {
    state.SkipWithError("engine configure failed");
    return;
  }
  const core::engine::Engine* engine = c.lag > 0 ? &lagged->engine() : plain.get();
  auto in = std::make_unique<core::PointFrame>();
  auto out = std::make_unique<core::MarkerFrame>();
  // The lag's step emits a frame once it holds more than `lag` (the output of frame f - lag).
  const auto step = [&]() {
    if (c.lag > 0) {
      (void)lagged->step(*in, *out);
    } else {
      plain->step(*in, *out);
    }
  };
  std::uint64_t f = 0;
  double first_us = 0.0;  // the first step: nothing tracked yet, identification from scratch
  for (; f < bench_engine::kWarmupFrames; ++f) {
    scene.frame(f, *in);
    const auto t0 = std::chrono::steady_clock::now();
    step();
    if (f == 0) {
      first_us =
          std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    }
  }
  // What the clock calls themselves add to one CPU-time sample (median of empty samples).
  std::vector<double> empty_us;
  for (int i = 0; i < 501; ++i) {
    const std::int64_t c0 = thread_cpu_ns();
    benchmark::DoNotOptimize(std::chrono::steady_clock::now());
    benchmark::DoNotOptimize(std::chrono::steady_clock::now());
    empty_us.push_back(static_cast<double>(thread_cpu_ns() - c0) * 1e-3);
  }
  std::nth_element(empty_us.begin(), empty_us.begin() + 250, empty_us.end());
  state.counters["cpu_clock_us"] = empty_us[250];
  const std::uint64_t scratch_before = engine->scratch_runs();
  std::vector<double> times_us;
  std::vector<double> cpu_us;
  times_us.reserve(static_cast<std::size_t>(state.max_iterations));
  cpu_us.reserve(static_cast<std::size_t>(state.max_iterations));
  double points = 0.0;
  double measured = 0.0;
  for (auto _ : state) {
    scene.frame(f++, *in);
    points += static_cast<double>(in->points.size());
    const std::int64_t c0 = thread_cpu_ns();
    const auto t0 = std::chrono::steady_clock::now();
    step();
    const auto t1 = std::chrono::steady_clock::now();
    const std::int64_t c1 = thread_cpu_ns();
    benchmark::DoNotOptimize(out->markers.size());
    benchmark::ClobberMemory();
    const double s = std::chrono::duration<double>(t1 - t0).count();
    state.SetIterationTime(s);
    times_us.push_back(s * 1e6);
    cpu_us.push_back(static_cast<double>(c1 - c0) * 1e-3);
    for (const core::MarkerSample& m : out->markers) {
      measured += m.state == core::MarkerState::kMeasured ? 1.0 : 0.0;
    }
  }
  if (times_us.empty()) {
    return;
  }
  const auto n = static_cast<double>(times_us.size());
  double sum = 0.0;
  for (double t : times_us) {
    sum += t;
  }
  std::sort(times_us.begin(), times_us.end());
  std::sort(cpu_us.begin(), cpu_us.end());
  const auto quantile = [&](const std::vector<double>& v, double q) {
    const auto i = static_cast<std::size_t>(q * (n - 1.0) + 0.5);
    return v[std::min(i, v.size() - 1)];
  };
  const auto at = [&](double q) { return quantile(times_us, q); };
  double cpu_sum = 0.0;
  for (double t : cpu_us) {
    cpu_sum += t;
  }
  state.counters["cpu_mean_us"] = cpu_sum / n;
  state.counters["cpu_p99_us"] = quantile(cpu_us, 0.99);
  state.counters["mean_us"] = sum / n;
  state.counters["p50_us"] = at(0.50);
  state.counters["p99_us"] = at(0.99);
  state.counters["max_us"] = times_us.back();
  state.counters["first_us"] = first_us;
  state.counters["points"] = points / n;
  state.counters["measured_share"] = measured / (n * static_cast<double>(c.markers));
  state.counters["scratch_share"] =
      static_cast<double>(engine->scratch_runs() - scratch_before) / n;
}

void register_case(const Case& c) {
  const std::string name = (c.lag > 0 ? "lagged_step/" : "engine_step/") + c.kind + "/" +
                           std::to_string(c.markers) + "m/" + std::to_string(c.ghosts) + "g" +
                           (c.lag > 0 ? "/lag" + std::to_string(c.lag) : std::string());
  benchmark::RegisterBenchmark(name.c_str(), [c](benchmark::State& s) { run_case(s, c); })
      ->Iterations(static_cast<benchmark::IterationCount>(timed_frames(c)))
      ->UseManualTime()
      ->Unit(benchmark::kMicrosecond);
}

}  // namespace

int main(int argc, char** argv) {
  for (std::size_t m : {8U, 32U, 64U, 128U}) {
    for (std::size_t g : {0U, 16U, 64U}) {
      register_case({"typical", m, g});
    }
  }
  register_case({"anonymous", 64, 16});
  register_case({"packed", 64, 16});
  register_case({"packed", 128, 64});
  register_case({"mismatch", 64, 16});
  for (std::size_t m : {32U, 64U, 128U}) {
    register_case({"typical", m, 16, 50});
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
