// Costs of core::dsp filtering and interpolation: the streaming SOS step per sample (orders 2,
// 4, 8), whole-segment zero-phase throughput (samples/s, SciPy odd padding and the default
// quadratic end fit), and gap interpolation per gap. Results in docs/FILTERS.md.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/dsp/butterworth.hpp"
#include "core/dsp/interpolate.hpp"
#include "core/dsp/sos_filter.hpp"
#include "core/dsp/zero_phase.hpp"

namespace {

std::vector<double> signal_of(std::size_t n) {
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / 200.0;
    x[i] = 500.0 + 100.0 * std::sin(2.0 * 3.14159 * 1.1 * t) + std::sin(static_cast<double>(i));
  }
  return x;
}

void BM_SosStep(benchmark::State& state) {
  const int order = static_cast<int>(state.range(0));
  core::dsp::Sos sos;
  if (core::dsp::design_butterworth(order, 4.0, 200.0, core::dsp::BandType::kLowPass, sos) !=
      core::Status::kOk) {
    state.SkipWithError("design failed");
    return;
  }
  core::dsp::SosFilter f;
  (void)f.configure(sos);
  f.reset_steady(500.0);
  const std::vector<double> x = signal_of(1024);
  for (auto _ : state) {
    double acc = 0.0;
    for (double v : x) {
      acc += f.step(v);
    }
    benchmark::DoNotOptimize(acc);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(x.size()));
}
BENCHMARK(BM_SosStep)->Arg(2)->Arg(4)->Arg(8);

void BM_ZeroPhase(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  core::dsp::Sos sos;
  (void)core::dsp::design_butterworth(4, 4.0, 200.0, core::dsp::BandType::kLowPass, sos);
  core::dsp::ZeroPhaseOptions opt;
  opt.end = state.range(1) == 0 ? core::dsp::EndMode::kOdd : core::dsp::EndMode::kQuadratic;
  opt.fit_samples = core::dsp::end_fit_samples(4.0, 200.0);
  const std::vector<double> x = signal_of(n);
  std::vector<double> y(n);
  std::vector<double> scratch(core::dsp::zero_phase_scratch_size(sos, n, opt));
  for (auto _ : state) {
    benchmark::DoNotOptimize(core::dsp::zero_phase_filter(sos, x.data(), y.data(), n,
                                                          scratch.data(), scratch.size(), opt));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
  state.SetLabel(core::dsp::to_string(opt.end));
}
BENCHMARK(BM_ZeroPhase)->ArgsProduct({{100, 1000, 10000}, {0, 1}});

void BM_Interpolate(benchmark::State& state) {
  const auto method = static_cast<core::dsp::InterpMethod>(state.range(0));
  const auto k = static_cast<std::size_t>(state.range(1));  // knots per side
  constexpr std::size_t kGap = 30;
  const std::vector<double> x = signal_of(2 * k + kGap);
  std::vector<double> t;
  std::vector<double> y;
  for (std::size_t i = 0; i < k; ++i) {
    t.push_back(static_cast<double>(i));
    y.push_back(x[i]);
  }
  for (std::size_t i = k + kGap; i < 2 * k + kGap; ++i) {
    t.push_back(static_cast<double>(i));
    y.push_back(x[i]);
  }
  std::vector<double> tq(kGap);
  for (std::size_t i = 0; i < kGap; ++i) {
    tq[i] = static_cast<double>(k + i);
  }
  std::vector<double> yq(kGap);
  std::vector<double> scratch(core::dsp::interpolate_scratch_size(t.size()));
  for (auto _ : state) {
    benchmark::DoNotOptimize(core::dsp::interpolate(method, t.data(), y.data(), t.size(), k,
                                                    tq.data(), yq.data(), kGap, scratch.data(),
                                                    scratch.size()));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kGap));
  state.SetLabel(core::dsp::to_string(method));
}
BENCHMARK(BM_Interpolate)->ArgsProduct({{0, 1, 2, 3, 4}, {4, 16}});

void BM_Design(benchmark::State& state) {
  const int order = static_cast<int>(state.range(0));
  for (auto _ : state) {
    core::dsp::Sos sos;
    benchmark::DoNotOptimize(
        core::dsp::design_butterworth(order, 4.0, 200.0, core::dsp::BandType::kLowPass, sos));
    benchmark::DoNotOptimize(sos);
  }
}
BENCHMARK(BM_Design)->Arg(4)->Arg(8);

}  // namespace

BENCHMARK_MAIN();
