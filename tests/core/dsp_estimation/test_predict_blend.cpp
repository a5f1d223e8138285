// Average-velocity prediction (the study's definition), polynomial reference, reappearance blend.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/dsp/blend.hpp"
#include "core/dsp/predict.hpp"

using core::Status;
using core::Vec3f;
using namespace core::dsp;

TEST_CASE("average velocity is exact on a constant-velocity line") {
  AverageVelocityPredictor pr;
  REQUIRE(pr.configure(AverageVelocityParams{}) == Status::kOk);
  const Vec3f p0(100.0F, -20.0F, 900.0F);
  const Vec3f v(1.5F, -0.25F, 0.75F);  // mm per frame
  CHECK(pr.freeze() == Status::kNoData);
  for (int t = 0; t < 30; ++t) {
    pr.push(p0 + v * static_cast<float>(t));
  }
  CHECK(pr.size() == 30);
  REQUIRE(pr.freeze() == Status::kOk);
  CHECK(pr.frozen());
  CHECK((pr.velocity_mm_per_frame() - v).norm() < 1e-5F);
  for (int k = 1; k <= 60; k += 7) {
    CHECK((pr.predict(k) - (p0 + v * static_cast<float>(29 + k))).norm() < 1e-3F);
  }
  pr.push(p0);
  CHECK_FALSE(pr.frozen());
}

TEST_CASE("average velocity = mean of the last n per-frame differences (study's definition)") {
  std::vector<Vec3f> h;
  std::uint32_t st = 7U;
  for (int t = 0; t < 70; ++t) {
    st = st * 1664525U + 1013904223U;
    const float r = static_cast<float>(st >> 8) / 16777216.0F;
    h.emplace_back(static_cast<float>(t) * 2.0F + 5.0F * r, std::sin(static_cast<float>(t)) * 9.0F,
                   r * r * 3.0F);
  }
  for (int n : {1, 2, 3, 12, 22, 63}) {
    CAPTURE(n);
    AverageVelocityParams prm{};
    prm.n_diffs = n;
    AverageVelocityPredictor pr;
    REQUIRE(pr.configure(prm) == Status::kOk);
    for (const Vec3f& p : h) {
      pr.push(p);
    }
    CHECK(pr.size() == kMaxPredictorHistory);
    REQUIRE(pr.freeze() == Status::kOk);
    Vec3f mean = Vec3f::Zero();
    const std::size_t last = h.size() - 1;
    for (int i = 0; i < n; ++i) {
      mean += h[last - static_cast<std::size_t>(i)] - h[last - static_cast<std::size_t>(i) - 1];
    }
    mean /= static_cast<float>(n);
    CHECK((pr.velocity_mm_per_frame() - mean).norm() < 1e-4F);
    CHECK((pr.anchor_mm() - h.back()).norm() == 0.0F);
    CHECK((pr.predict(3) - (h.back() + 3.0F * mean)).norm() < 1e-3F);
    CHECK(pr.history(0) == h.back());
    CHECK(pr.history(5) == h[last - 5]);
  }
  // Short history: the differences available are averaged.
  AverageVelocityPredictor pr;
  REQUIRE(pr.configure(AverageVelocityParams{}) == Status::kOk);
  pr.push(Vec3f(0.0F, 0.0F, 0.0F));
  REQUIRE(pr.freeze() == Status::kOk);
  CHECK(pr.velocity_mm_per_frame().norm() == 0.0F);
  pr.push(Vec3f(1.0F, 0.0F, 0.0F));
  pr.push(Vec3f(3.0F, 0.0F, 0.0F));
  REQUIRE(pr.freeze() == Status::kOk);
  CHECK(pr.velocity_mm_per_frame()(0) == Approx(1.5F));
  AverageVelocityParams bad{};
  bad.n_diffs = 0;
  CHECK(pr.configure(bad) == Status::kInvalidArgument);
  bad.n_diffs = 64;
  CHECK(pr.configure(bad) == Status::kInvalidArgument);
}

TEST_CASE("smoothed average velocity: needs scratch, removes noise on a noisy line") {
  AverageVelocityParams prm{};
  prm.smooth = true;
  prm.smooth_frames = 50;
  prm.n_diffs = 13;
  prm.smoother = default_kalman_params(KalmanOrder::kAcceleration, 200.0F);
  AverageVelocityPredictor sm;
  REQUIRE(sm.configure(prm) == Status::kOk);
  AverageVelocityParams raw_prm{};
  raw_prm.n_diffs = 2;
  AverageVelocityPredictor raw;
  REQUIRE(raw.configure(raw_prm) == Status::kOk);
  const Vec3f v(2.0F, 1.0F, -1.0F);
  std::uint32_t st = 3U;
  for (int t = 0; t < 64; ++t) {
    st = st * 1664525U + 1013904223U;
    const float e = (static_cast<float>(st >> 8) / 16777216.0F - 0.5F) * 2.0F;
    const Vec3f p = v * static_cast<float>(t) + Vec3f(e, -e, 0.5F * e);
    sm.push(p);
    raw.push(p);
  }
  CHECK(sm.freeze() == Status::kTooLarge);
  RtsScratchStorage<64> scratch;
  REQUIRE(sm.freeze(scratch.view()) == Status::kOk);
  REQUIRE(raw.freeze() == Status::kOk);
  const Vec3f truth = v * 83.0F;
  const float err_sm = (sm.predict(20) - truth).norm();
  const float err_raw = (raw.predict(20) - truth).norm();
  CHECK(err_sm < 5.0F);
  CHECK(err_sm < err_raw);
}

TEST_CASE("polynomial extrapolation is exact on a polynomial of its degree") {
  std::vector<Vec3f> h;
  for (int t = 0; t < 30; ++t) {
    const float x = static_cast<float>(t);
    h.emplace_back(3.0F + 0.5F * x, 1.0F - 0.02F * x * x, 0.001F * x * x * x - 0.1F * x);
  }
  Vec3f out;
  REQUIRE(polynomial_extrapolate(h.data(), 30, 20, 3, 10, &out) == Status::kOk);
  const float x = 39.0F;
  CHECK(out(0) == Approx(3.0F + 0.5F * x).epsilon(1e-4));
  CHECK(out(1) == Approx(1.0F - 0.02F * x * x).epsilon(1e-4));
  CHECK(out(2) == Approx(0.001F * x * x * x - 0.1F * x).epsilon(1e-3));
  REQUIRE(polynomial_extrapolate(h.data(), 30, 2, 1, 1, &out) == Status::kOk);
  CHECK(out(0) == Approx(3.0F + 0.5F * 30.0F));
  CHECK(polynomial_extrapolate(h.data(), 30, 31, 1, 1, &out) == Status::kInvalidArgument);
  CHECK(polynomial_extrapolate(h.data(), 30, 3, 3, 1, &out) == Status::kInvalidArgument);
  CHECK(polynomial_extrapolate(h.data(), 30, 5, 4, 1, &out) == Status::kInvalidArgument);
}

TEST_CASE("reappearance blend follows the study's n-frame rule exactly") {
  ReappearanceBlend b;
  REQUIRE(b.configure(4) == Status::kOk);
  CHECK_FALSE(b.active());
  CHECK(b.step(Vec3f(1.0F, 2.0F, 3.0F)) == Vec3f(1.0F, 2.0F, 3.0F));  // no blend: data
  // Hand-computed, n = 4, prediction 0, data 10, 12, 14, 16 (x only):
  //   o1 = 0 + 1/4 (10 - 0) = 2.5;  o2 = 2.5 + 2/4 (12 - 2.5) = 7.25
  //   o3 = 7.25 + 3/4 (14 - 7.25) = 12.3125;  o4 = 16 (4/4); then the data.
  b.start(Vec3f(0.0F, 100.0F, 0.0F));
  CHECK(b.active());
  const float data[] = {10.0F, 12.0F, 14.0F, 16.0F, 18.0F};
  const float want[] = {2.5F, 7.25F, 12.3125F, 16.0F, 18.0F};
  for (int i = 0; i < 5; ++i) {
    const Vec3f o = b.step(Vec3f(data[i], 100.0F, -4.0F));
    CHECK(o(0) == Approx(want[i]).epsilon(1e-6));
    CHECK(o(1) == Approx(100.0F));
    CHECK(b.steps_done() == (i < 4 ? i + 1 : 4));
    CHECK(b.active() == (i < 3));
  }
  // Default n = 10: first output moves 1/10 of the way.
  ReappearanceBlend d;
  REQUIRE(d.configure() == Status::kOk);
  CHECK(d.n_frames() == 10);
  d.start(Vec3f::Zero());
  CHECK(d.step(Vec3f(50.0F, 0.0F, 0.0F))(0) == Approx(5.0F));
  CHECK(d.step(Vec3f(50.0F, 0.0F, 0.0F))(0) == Approx(5.0F + 0.2F * 45.0F));
  d.cancel();
  CHECK_FALSE(d.active());
  CHECK(d.step(Vec3f(7.0F, 0.0F, 0.0F))(0) == 7.0F);
  CHECK(d.configure(0) == Status::kInvalidArgument);
  REQUIRE(d.configure(1) == Status::kOk);
  d.start(Vec3f::Zero());
  CHECK(d.step(Vec3f(9.0F, 0.0F, 0.0F))(0) == 9.0F);
}
