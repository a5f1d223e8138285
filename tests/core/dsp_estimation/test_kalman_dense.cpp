// Kalman3's hot path (predict/update on the used n x n block, the structure of F and of the
// Joseph form written out) against the dense 4x4 Eigen form it replaced (kept here as the
// reference): the same state and covariance, compared with ==, on random sequences with
// missing frames and restarts, for every order and random noise parameters. The engine's
// decisions depend on these bits (gates, predictions), so equal to the last bit is the point.
#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <cstdint>

#include "core/dsp/kalman.hpp"

using core::Status;
using core::Vec3f;
using namespace core::dsp;

namespace {

/// The dense form of Kalman3's predict and update (as before the structured hot path).
struct DenseKalman {
  KalmanModel m;
  KalmanState x = KalmanState::Zero();
  KalmanMatrix P = KalmanMatrix::Zero();
  Eigen::Matrix<double, 1, 3> innov = Eigen::Matrix<double, 1, 3>::Zero();

  void reset(const Vec3f& pos) {
    x.setZero();
    x.row(0) = pos.cast<double>().transpose();
    P = m.P0;
  }
  void predict() {
    x = m.F * x;
    const KalmanMatrix fp = m.F * P;
    P = fp * m.F.transpose() + m.Q;
  }
  void update(const Vec3f& z) {
    const double s = P(0, 0) + m.r2;
    const Eigen::Matrix<double, kMaxKalmanStates, 1> k = P.col(0) / s;
    innov = z.cast<double>().transpose() - x.row(0);
    x += k * innov;
    KalmanMatrix ikh = KalmanMatrix::Identity();
    ikh.col(0) -= k;
    const KalmanMatrix ip = ikh * P;
    const KalmanMatrix krk = (k * k.transpose()) * m.r2;
    P = ip * ikh.transpose() + krk;
  }
};

struct Rng {
  std::uint32_t s;
  float uniform() {  // [0, 1)
    s = s * 1664525U + 1013904223U;
    return static_cast<float>(s >> 8) / 16777216.0F;
  }
};

}  // namespace

TEST_CASE("Kalman3 equals the dense 4x4 form bit for bit on random sequences") {
  const KalmanOrder orders[] = {KalmanOrder::kVelocity, KalmanOrder::kAcceleration,
                                KalmanOrder::kJerk};
  int compared = 0;
  for (const KalmanOrder order : orders) {
    for (std::uint32_t seed = 1; seed <= 12; ++seed) {
      Rng rng{seed * 7919U + static_cast<std::uint32_t>(order)};
      KalmanParams p = default_kalman_params(order, seed % 2 == 0 ? 200.0F : 120.0F);
      p.measurement_noise_mm = 0.05F + 2.0F * rng.uniform();
      p.process_noise *= 0.01F + 10.0F * rng.uniform();
      Kalman3 kf;
      REQUIRE(kf.configure(p) == Status::kOk);
      DenseKalman ref;
      ref.m = kf.model();
      Vec3f pos(1000.0F * rng.uniform() - 500.0F, 1000.0F * rng.uniform(),
                2000.0F * rng.uniform() - 1000.0F);
      Vec3f vel(5.0F * rng.uniform() - 2.5F, 5.0F * rng.uniform() - 2.5F,
                5.0F * rng.uniform() - 2.5F);
      kf.reset(pos);
      ref.reset(pos);
      for (int t = 0; t < 600; ++t) {
        vel += Vec3f(rng.uniform() - 0.5F, rng.uniform() - 0.5F, rng.uniform() - 0.5F);
        pos += vel;
        const float u = rng.uniform();
        if (u < 0.01F) {
          kf.reset(pos);  // a restart after a long gap
          ref.reset(pos);
        } else if (u < 0.2F) {
          kf.step_missing();
          ref.predict();
        } else {
          const Vec3f z =
              pos + Vec3f(rng.uniform() - 0.5F, rng.uniform() - 0.5F, rng.uniform() - 0.5F);
          kf.step(z);
          ref.predict();
          ref.update(z);
          for (int c = 0; c < 3; ++c) {
            REQUIRE(kf.last_innovation_mm()(c) == static_cast<float>(ref.innov(c)));
          }
        }
        for (int i = 0; i < kMaxKalmanStates; ++i) {
          for (int c = 0; c < 3; ++c) {
            REQUIRE(kf.state()(i, c) == ref.x(i, c));
          }
          for (int j = 0; j < kMaxKalmanStates; ++j) {
            REQUIRE(kf.covariance()(i, j) == ref.P(i, j));
          }
        }
        ++compared;
      }
    }
  }
  CHECK(compared == 3 * 12 * 600);
}
