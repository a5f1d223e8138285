// Micro-benchmarks of the core's basic pieces (fixed containers, the SPSC ring, the baseline
// labeler). Run: build/host/bench/bench_core
#include <benchmark/benchmark.h>

#include "core/source_id_labeler.hpp"
#include "core/spsc_ring.hpp"

static void BM_SpscPushPop(benchmark::State& state) {
  static core::SpscRing<std::uint64_t, 1024> ring;
  std::uint64_t v = 0;
  for (auto _ : state) {
    (void)ring.push(v);
    (void)ring.pop(v);
    benchmark::DoNotOptimize(v);
  }
}
BENCHMARK(BM_SpscPushPop);

static void BM_SourceIdLabeler(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  static core::SourceIdLabeler l;
  (void)l.configure(n);
  static core::PointFrame in;
  static core::MarkerFrame out;
  in.points.clear();
  for (std::size_t i = 0; i < n; ++i) {
    core::Point p;
    p.source_id = static_cast<std::uint32_t>(i + 1);
    (void)in.points.push_back(p);
  }
  for (auto _ : state) {
    l.step(in, out);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_SourceIdLabeler)->Arg(8)->Arg(32)->Arg(64)->Arg(128);

BENCHMARK_MAIN();
