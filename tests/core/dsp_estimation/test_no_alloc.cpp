// Every real-time part of the estimation toolkit runs thousands of frames after arm() without a
// single allocation (operator new or malloc/calloc/realloc).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>

#include <Eigen/Geometry>

#include "alloc_counter.hpp"
#include "core/dsp/blend.hpp"
#include "core/dsp/distance_constraints.hpp"
#include "core/dsp/kalman.hpp"
#include "core/dsp/predict.hpp"
#include "core/dsp/rigid_fit.hpp"
#include "core/dsp/rts.hpp"

using core::Status;
using core::Vec3f;
using namespace core::dsp;

namespace {
// Configured before arm() (configure phase), like the engine does.
struct Parts {
  Kalman3 k2, k3, k4;
  FixedLagRts<32> lag;
  AverageVelocityPredictor raw, smooth;
  RtsScratchStorage<64> scratch;
  ReappearanceBlend blend;
  ClusterPoints ref;
  float seg[3 * 64] = {};
  std::uint8_t valid[64] = {};
  float seg_out[3 * 64] = {};
};
}  // namespace

TEST_CASE("estimation toolkit: zero allocations in the run phase") {
  static Parts p;
  REQUIRE(p.k2.configure(default_kalman_params(KalmanOrder::kVelocity, 200.0F)) == Status::kOk);
  REQUIRE(p.k3.configure(default_kalman_params(KalmanOrder::kAcceleration, 200.0F)) == Status::kOk);
  REQUIRE(p.k4.configure(default_kalman_params(KalmanOrder::kJerk, 200.0F)) == Status::kOk);
  REQUIRE(p.lag.configure(default_kalman_params(KalmanOrder::kAcceleration, 200.0F)) ==
          Status::kOk);
  AverageVelocityParams ap{};
  REQUIRE(p.raw.configure(ap) == Status::kOk);
  ap.smooth = true;
  ap.smoother = default_kalman_params(KalmanOrder::kAcceleration, 200.0F);
  REQUIRE(p.smooth.configure(ap) == Status::kOk);
  REQUIRE(p.blend.configure(10) == Status::kOk);
  for (int i = 0; i < 4; ++i) {
    (void)p.ref.push_back(Vec3f(static_cast<float>(i * i) * 10.0F, static_cast<float>(i) * 25.0F,
                                static_cast<float>(i % 2) * 30.0F));
  }
  KalmanParams seg_params = default_kalman_params(KalmanOrder::kJerk, 200.0F);

  double sink = 0.0;
  alloc_counter::arm();
  for (int t = 0; t < 5000; ++t) {
    const float tt = static_cast<float>(t) * 0.005F;
    const Vec3f z(300.0F * std::sin(tt), 100.0F * std::cos(2.0F * tt), 900.0F + 10.0F * tt);
    const bool seen = (t % 50) < 40;
    for (Kalman3* k : {&p.k2, &p.k3, &p.k4}) {
      if (t == 0) {
        k->reset(z);
      } else if (seen) {
        k->step(z);
      } else {
        k->step_missing();
      }
      float sd = 0.0F;
      sink += static_cast<double>(k->predict_ahead(10, &sd)(0) + sd);
    }
    if (seen) {
      p.lag.step(z);
      p.raw.push(z);
      p.smooth.push(z);
      sink += static_cast<double>(p.blend.step(z)(1));
    } else {
      p.lag.step_missing();
      if ((t % 50) == 40) {
        (void)p.raw.freeze();
        (void)p.smooth.freeze(p.scratch.view());
        p.blend.start(p.raw.predict(10));
      }
      sink += static_cast<double>(p.raw.predict(t % 50 - 39)(0) + p.smooth.predict(3)(2));
    }
    Vec3f sp;
    Vec3f sv;
    float ssd = 0.0F;
    if (p.lag.smoothed(p.lag.frames() - 1, &sp, &sv, &ssd) == Status::kOk) {
      sink += static_cast<double>(sp(0) + sv(1) + ssd);
    }
    NeighbourList nb;
    (void)nb.push_back(DistanceConstraint{Vec3f::Zero(), 100.0F, 1.0F});
    (void)nb.push_back(DistanceConstraint{Vec3f(50.0F, 0.0F, 0.0F), 90.0F, 1.0F});
    const DistanceCorrectionResult dr = correct_distances(z, nb);
    sink += static_cast<double>(dr.pos_mm(0));
    ClusterPoints obs;
    const Eigen::Matrix3f R = Eigen::AngleAxisf(tt, Vec3f::UnitZ()).toRotationMatrix();
    for (const Vec3f& r : p.ref) {
      (void)obs.push_back(R * r + z);
    }
    const RigidFitResult fr = fit_rigid(p.ref, obs, 0x7U);
    (void)predict_hidden(fr, p.ref, 0x7U, obs);
    sink += static_cast<double>(obs[3](0) + fr.rms_residual_mm);
    Vec3f poly;
    if (p.raw.size() >= 20 && polynomial_extrapolate(&p.ref[0], 4, 4, 2, 3, &poly) == Status::kOk) {
      sink += static_cast<double>(poly(0));
    }
    if (t % 100 == 0) {
      for (int i = 0; i < 64; ++i) {
        p.seg[3 * i] = z(0) + static_cast<float>(i);
        p.seg[3 * i + 1] = z(1);
        p.seg[3 * i + 2] = z(2);
        p.valid[i] = (i % 7) != 3 ? 1 : 0;
      }
      if (rts_smooth_segment(seg_params, p.seg, p.valid, 64, p.seg_out, nullptr, nullptr,
                             p.scratch.view()) == Status::kOk) {
        sink += static_cast<double>(p.seg_out[10]);
      }
    }
  }
  const auto allocations = alloc_counter::disarm();
  CHECK(allocations == 0);
  CHECK(std::isfinite(sink));
}
