// Google Benchmark: per-sample cost of the core/dsp estimation toolkit. Results in docs/KALMAN.md.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/dsp/kalman.hpp"
#include "core/dsp/predict.hpp"
#include "core/dsp/rigid_fit.hpp"
#include "core/dsp/rts.hpp"

using namespace core::dsp;
using core::Vec3f;

namespace {

std::vector<Vec3f> make_track(std::size_t n) {
  std::vector<Vec3f> v(n);
  for (std::size_t i = 0; i < n; ++i) {
    const float t = static_cast<float>(i) * 0.005F;
    v[i] = Vec3f(300.0F * std::sin(3.0F * t), 200.0F * std::cos(2.0F * t), 900.0F + 50.0F * t);
  }
  return v;
}

void BM_Kalman3Step(benchmark::State& state) {
  const auto order = static_cast<KalmanOrder>(state.range(0));
  Kalman3 k;
  if (k.configure(default_kalman_params(order, 200.0F)) != core::Status::kOk) {
    state.SkipWithError("configure");
    return;
  }
  const std::vector<Vec3f> z = make_track(4096);
  k.reset(z[0]);
  std::size_t i = 0;
  for (auto _ : state) {
    k.step(z[i]);
    benchmark::DoNotOptimize(k.state());
    i = (i + 1) & 4095U;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_Kalman3Step)->Arg(2)->Arg(3)->Arg(4);

void BM_Kalman3PredictAhead(benchmark::State& state) {
  Kalman3 k;
  (void)k.configure(default_kalman_params(KalmanOrder::kAcceleration, 200.0F));
  const std::vector<Vec3f> z = make_track(64);
  k.reset(z[0]);
  for (const Vec3f& p : z) {
    k.step(p);
  }
  int a = 1;
  for (auto _ : state) {
    float sd = 0.0F;
    benchmark::DoNotOptimize(k.predict_ahead(a, &sd));
    benchmark::DoNotOptimize(sd);
    a = a % 60 + 1;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_Kalman3PredictAhead);

template <int W>
void BM_FixedLagRts(benchmark::State& state) {
  FixedLagRts<W> rts;
  (void)rts.configure(default_kalman_params(KalmanOrder::kAcceleration, 200.0F));
  const int lag = static_cast<int>(state.range(0));
  const std::vector<Vec3f> z = make_track(4096);
  rts.reset(z[0]);
  for (int i = 1; i < W; ++i) {
    rts.step(z[static_cast<std::size_t>(i)]);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    rts.step(z[i]);
    Vec3f p;
    (void)rts.smoothed(lag, &p);
    benchmark::DoNotOptimize(p);
    i = (i + 1) & 4095U;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK_TEMPLATE(BM_FixedLagRts, 16)->Arg(10);
BENCHMARK_TEMPLATE(BM_FixedLagRts, 64)->Arg(10)->Arg(50);

void BM_AverageVelocity(benchmark::State& state) {
  AverageVelocityParams p{};
  p.smooth = state.range(0) != 0;
  p.smoother = default_kalman_params(KalmanOrder::kAcceleration, 200.0F);
  AverageVelocityPredictor pr;
  (void)pr.configure(p);
  const std::vector<Vec3f> z = make_track(64);
  for (const Vec3f& q : z) {
    pr.push(q);
  }
  RtsScratchStorage<64> scratch;
  int k = 1;
  for (auto _ : state) {
    // One gap start (freeze) plus one prediction: the cost of the first missing frame.
    (void)pr.freeze(scratch.view());
    benchmark::DoNotOptimize(pr.predict(k));
    k = k % 30 + 1;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_AverageVelocity)->Arg(0)->Arg(1);

void BM_RigidFit(benchmark::State& state) {
  const int members = static_cast<int>(state.range(0));
  ClusterPoints ref;
  ClusterPoints obs;
  const Eigen::Matrix3f r =
      Eigen::AngleAxisf(0.7F, Vec3f(0.3F, 0.5F, 0.8F).normalized()).toRotationMatrix();
  for (int i = 0; i < members; ++i) {
    const Vec3f p(static_cast<float>(i * 17 % 50), static_cast<float>(i * 31 % 70),
                  static_cast<float>(i * i % 40));
    (void)ref.push_back(p);
    (void)obs.push_back(r * p + Vec3f(10.0F, 20.0F, 30.0F));
  }
  const std::uint32_t mask = (1U << static_cast<unsigned>(members)) - 1U - 1U;  // member 0 hidden
  for (auto _ : state) {
    const RigidFitResult f = fit_rigid(ref, obs, mask);
    benchmark::DoNotOptimize(f.transform.apply(ref[0]));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_RigidFit)->Arg(4)->Arg(8)->Arg(16);

void BM_RtsSegment(benchmark::State& state) {
  const auto order = static_cast<KalmanOrder>(state.range(0));
  const std::size_t n = 2000;
  const std::vector<Vec3f> z = make_track(n);
  std::vector<float> out(3 * n);
  std::vector<double> scratch(rts_scratch_doubles(n));
  const KalmanParams p = default_kalman_params(order, 200.0F);
  for (auto _ : state) {
    const core::Status s = rts_smooth_segment(p, z[0].data(), nullptr, n, out.data(), nullptr,
                                              nullptr, RtsScratch{scratch.data(), scratch.size()});
    benchmark::DoNotOptimize(s);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * static_cast<long>(n)));
}
BENCHMARK(BM_RtsSegment)->Arg(2)->Arg(3)->Arg(4);

}  // namespace

BENCHMARK_MAIN();
