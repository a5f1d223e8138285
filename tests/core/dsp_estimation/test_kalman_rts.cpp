// Kalman3 and the RTS smoothers against an independent dense batch MAP solution of the same
// model: minimise (x0 - m0)' P0^-1 (x0 - m0) + sum_valid (z_t - x_t[0])^2 / r^2
//                + sum_t (x_{t+1} - F x_t)' Q^-1 (x_{t+1} - F x_t)
// with dynamic Eigen matrices (test only). The RTS smoother must equal this solution; the filter
// must equal its last element on every prefix.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/dsp/kalman.hpp"
#include "core/dsp/rts.hpp"

using core::Status;
using core::Vec3f;
using namespace core::dsp;

namespace {

struct Sequence {
  std::vector<float> z;  // n x 3
  std::vector<std::uint8_t> valid;
  std::size_t n = 0;
};

Sequence make_sequence(std::size_t n, std::uint32_t seed, bool gaps) {
  Sequence s;
  s.n = n;
  s.z.resize(3 * n);
  s.valid.assign(n, 1);
  std::uint32_t st = seed;
  auto noise = [&]() {
    st = st * 1664525U + 1013904223U;
    return (static_cast<float>(st >> 8) / 16777216.0F - 0.5F) * 2.0F;
  };
  for (std::size_t t = 0; t < n; ++t) {
    const float tt = static_cast<float>(t) * 0.005F;
    s.z[3 * t + 0] = 400.0F + 250.0F * std::sin(6.0F * tt) + noise();
    s.z[3 * t + 1] = -120.0F + 80.0F * tt + 30.0F * std::cos(9.0F * tt) + noise();
    s.z[3 * t + 2] = 950.0F + 40.0F * tt * tt + noise();
  }
  if (gaps) {
    for (std::size_t t : {3U, 7U, 8U, 9U, 10U, 17U}) {
      if (t < n) {
        s.valid[t] = 0;
      }
    }
    s.valid[n - 1] = 0;  // a trailing missing frame too
    s.valid[n - 2] = 0;
  }
  return s;
}

// Dense batch MAP on frames [0, m) of the sequence (frame 0 must be valid: the prior sits there):
// the stacked, whitened residual system A x = y (prior rows L0^-1 (x0 - m0), measurement rows
// (z_t - x_t[0]) / r, process rows Lq^-1 (x_{t+1} - F x_t), with L L' the covariances) solved by
// column-pivoting QR in long double. QR on A keeps cond(A) = sqrt(cond(A'A)), which matters for
// the jerk model; the reference is then clearly more accurate than the code under test.
using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
Eigen::MatrixXd batch_map(const KalmanModel& km, const Sequence& s, std::size_t m) {
  const int n = km.n;
  const Eigen::Index N = static_cast<Eigen::Index>(m) * n;
  std::size_t meas = 0;
  for (std::size_t t = 1; t < m; ++t) {
    meas += s.valid[t] != 0 ? 1U : 0U;
  }
  const Eigen::Index rows =
      n + static_cast<Eigen::Index>(meas) + static_cast<Eigen::Index>(m - 1) * n;
  MatL A = MatL::Zero(rows, N);
  MatL y = MatL::Zero(rows, 3);
  const MatL F = km.F.topLeftCorner(n, n).cast<long double>();
  const MatL Q = km.Q.topLeftCorner(n, n).cast<long double>();
  const MatL P0 = km.P0.topLeftCorner(n, n).cast<long double>();
  const MatL Lq_inv = MatL(Q.llt().matrixL()).inverse();
  const MatL L0_inv = MatL(P0.llt().matrixL()).inverse();
  Eigen::Index row = 0;
  A.block(row, 0, n, n) = L0_inv;
  MatL m0 = MatL::Zero(n, 3);
  for (int c = 0; c < 3; ++c) {
    m0(0, c) = static_cast<long double>(s.z[static_cast<std::size_t>(c)]);
  }
  y.middleRows(row, n) = L0_inv * m0;
  row += n;
  const long double r = std::sqrt(static_cast<long double>(km.r2));
  for (std::size_t t = 1; t < m; ++t) {
    if (s.valid[t] != 0) {
      A(row, static_cast<Eigen::Index>(t) * n) = 1.0L / r;
      for (int c = 0; c < 3; ++c) {
        y(row, c) = static_cast<long double>(s.z[3 * t + static_cast<std::size_t>(c)]) / r;
      }
      ++row;
    }
  }
  for (std::size_t t = 0; t + 1 < m; ++t) {
    const Eigen::Index i = static_cast<Eigen::Index>(t) * n;
    A.block(row, i, n, n) = -Lq_inv * F;
    A.block(row, i + n, n, n) = Lq_inv;
    row += n;
  }
  const MatL x = A.colPivHouseholderQr().solve(y);  // rows t*n + k: derivative k of frame t
  return x.cast<double>();
}

KalmanParams params_for(KalmanOrder o) {
  KalmanParams p = default_kalman_params(o, 200.0F);
  p.measurement_noise_mm = 0.8F;
  return p;
}

}  // namespace

TEST_CASE("model: transition and exact process covariance of the continuous white-noise model") {
  const KalmanMatrix f = kalman_transition(3, 0.5);
  CHECK(f(0, 1) == Approx(0.5));
  CHECK(f(0, 2) == Approx(0.125));
  CHECK(f(1, 2) == Approx(0.5));
  CHECK(f(3, 3) == 0.0);
  const KalmanMatrix q = kalman_process_covariance(2, 0.1, 7.0);
  CHECK(q(0, 0) == Approx(7.0 * 0.001 / 3.0));
  CHECK(q(0, 1) == Approx(7.0 * 0.01 / 2.0));
  CHECK(q(1, 1) == Approx(0.7));
  // Exactness: two steps of dt = one step of 2 dt.
  for (int n = 2; n <= 4; ++n) {
    const KalmanMatrix f1 = kalman_transition(n, 0.3);
    const KalmanMatrix q1 = kalman_process_covariance(n, 0.3, 5.0);
    const KalmanMatrix two = f1 * q1 * f1.transpose() + q1;
    const KalmanMatrix direct = kalman_process_covariance(n, 0.6, 5.0);
    CHECK((two - direct).norm() <= 1e-12 * direct.norm());
  }
  KalmanParams bad{};
  bad.dt_s = 0.0F;
  KalmanModel m{};
  CHECK(build_kalman_model(bad, &m) == Status::kInvalidArgument);
  bad = KalmanParams{};
  bad.measurement_noise_mm = -1.0F;
  CHECK(build_kalman_model(bad, &m) == Status::kInvalidArgument);
  Kalman3 k;
  CHECK_FALSE(k.ready());
  CHECK(k.configure(bad) == Status::kInvalidArgument);
  CHECK_FALSE(k.ready());
}

TEST_CASE("whole-segment RTS equals the dense batch MAP solution, with missing observations") {
  for (KalmanOrder o : {KalmanOrder::kVelocity, KalmanOrder::kAcceleration, KalmanOrder::kJerk}) {
    for (bool gaps : {false, true}) {
      CAPTURE(static_cast<int>(o), gaps);
      const KalmanParams p = params_for(o);
      KalmanModel km{};
      REQUIRE(build_kalman_model(p, &km) == Status::kOk);
      const Sequence s = make_sequence(40, 11U + static_cast<std::uint32_t>(o), gaps);
      const Eigen::MatrixXd x = batch_map(km, s, s.n);
      std::vector<double> scratch(rts_scratch_doubles(s.n));
      std::vector<float> out(3 * s.n);
      std::vector<float> vel(3 * s.n);
      std::vector<float> sd(s.n);
      REQUIRE(rts_smooth_segment(p, s.z.data(), s.valid.data(), s.n, out.data(), vel.data(),
                                 sd.data(),
                                 RtsScratch{scratch.data(), scratch.size()}) == Status::kOk);
      double worst_pos = 0.0;
      double worst_vel = 0.0;
      for (std::size_t t = 0; t < s.n; ++t) {
        const Eigen::Index i = static_cast<Eigen::Index>(t) * km.n;
        for (int c = 0; c < 3; ++c) {
          const double ref = x(i, c);
          const double got = out[3 * t + static_cast<std::size_t>(c)];
          worst_pos = std::max(worst_pos, std::abs(got - ref) / 1000.0);
          const double vref = x(i + 1, c) / static_cast<double>(p.dt_s);
          const double vgot = vel[3 * t + static_cast<std::size_t>(c)];
          worst_vel = std::max(worst_vel, std::abs(vgot - vref) / (1.0 + std::abs(vref)));
        }
        CHECK(sd[t] > 0.0F);
        if (s.valid[t] != 0) {
          CHECK(sd[t] <= 0.8F);  // a measured frame: posterior variance below r^2
        }
      }
      // Positions are ~1000 mm in float: relative 1e-6 of that scale.
      CHECK(worst_pos < 1e-6);
      CHECK(worst_vel < 1e-5);
    }
  }
}

TEST_CASE("Kalman3 filter output equals the last element of the batch solution on every prefix") {
  for (KalmanOrder o : {KalmanOrder::kVelocity, KalmanOrder::kAcceleration, KalmanOrder::kJerk}) {
    CAPTURE(static_cast<int>(o));
    const KalmanParams p = params_for(o);
    Kalman3 k;
    REQUIRE(k.configure(p) == Status::kOk);
    const Sequence s = make_sequence(24, 5U, true);
    k.reset(Vec3f(s.z[0], s.z[1], s.z[2]));
    for (std::size_t t = 1; t < s.n; ++t) {
      if (s.valid[t] != 0) {
        k.step(Vec3f(s.z[3 * t], s.z[3 * t + 1], s.z[3 * t + 2]));
      } else {
        k.step_missing();
      }
      const Eigen::MatrixXd x = batch_map(k.model(), s, t + 1);
      const Eigen::Index last = static_cast<Eigen::Index>(t) * k.model().n;
      for (int c = 0; c < 3; ++c) {
        for (int d = 0; d < k.model().n; ++d) {
          const double ref = x(last + d, c);
          CAPTURE(t, d, c);
          CHECK(std::abs(k.state()(d, c) - ref) <= 1e-7 * (1.0 + std::abs(ref)));
        }
      }
    }
    CHECK(k.frames_missing() == 2);
  }
}

TEST_CASE("FixedLagRts smoothed estimates equal the batch solution of the data so far") {
  const KalmanParams p = params_for(KalmanOrder::kAcceleration);
  FixedLagRts<8> rts;
  REQUIRE(rts.configure(p) == Status::kOk);
  const Sequence s = make_sequence(30, 3U, true);
  rts.reset(Vec3f(s.z[0], s.z[1], s.z[2]));
  KalmanModel km{};
  REQUIRE(build_kalman_model(p, &km) == Status::kOk);
  for (std::size_t t = 1; t < s.n; ++t) {
    if (s.valid[t] != 0) {
      rts.step(Vec3f(s.z[3 * t], s.z[3 * t + 1], s.z[3 * t + 2]));
    } else {
      rts.step_missing();
    }
    CHECK(rts.frames() == std::min<int>(static_cast<int>(t) + 1, 8));
    const Eigen::MatrixXd x = batch_map(km, s, t + 1);
    for (int lag = 0; lag < rts.frames(); ++lag) {
      Vec3f pos;
      Vec3f vel;
      float sd = 0.0F;
      REQUIRE(rts.smoothed(lag, &pos, &vel, &sd) == Status::kOk);
      const Eigen::Index i = static_cast<Eigen::Index>(t - static_cast<std::size_t>(lag)) * km.n;
      for (int c = 0; c < 3; ++c) {
        CHECK(std::abs(static_cast<double>(pos(c)) - x(i, c)) < 1e-3);
        const double vref = x(i + 1, c) / static_cast<double>(p.dt_s);
        CHECK(std::abs(static_cast<double>(vel(c)) - vref) < 1e-5 * (1.0 + std::abs(vref)));
      }
      CHECK(sd > 0.0F);
    }
    Vec3f dummy;
    CHECK(rts.smoothed(rts.frames(), &dummy) == Status::kInvalidArgument);
  }
}

TEST_CASE("Kalman3 predict_ahead(k) equals k predict() steps, with growing expected error") {
  for (KalmanOrder o : {KalmanOrder::kVelocity, KalmanOrder::kAcceleration, KalmanOrder::kJerk}) {
    Kalman3 k;
    REQUIRE(k.configure(params_for(o)) == Status::kOk);
    const Sequence s = make_sequence(20, 9U, false);
    k.reset(Vec3f(s.z[0], s.z[1], s.z[2]));
    for (std::size_t t = 1; t < s.n; ++t) {
      k.step(Vec3f(s.z[3 * t], s.z[3 * t + 1], s.z[3 * t + 2]));
    }
    float prev_sd = 0.0F;
    Kalman3 stepped = k;
    for (int a = 1; a <= 30; ++a) {
      stepped.step_missing();
      float sd = 0.0F;
      const Vec3f p = k.predict_ahead(a, &sd);
      CHECK((p - stepped.position_mm()).norm() < 1e-3F);
      CHECK(sd == Approx(stepped.position_std_mm()).epsilon(1e-4));
      CHECK(sd > prev_sd);
      prev_sd = sd;
    }
    CHECK(stepped.frames_missing() == 30);
  }
}

TEST_CASE("Kalman3 follows a constant-velocity line exactly (order 2, noise-free)") {
  Kalman3 k;
  REQUIRE(k.configure(params_for(KalmanOrder::kVelocity)) == Status::kOk);
  const Vec3f v_mm_per_s(300.0F, -50.0F, 20.0F);
  const Vec3f p0(10.0F, 20.0F, 30.0F);
  k.reset(p0, v_mm_per_s);
  for (int t = 1; t < 100; ++t) {
    k.step(p0 + v_mm_per_s * (0.005F * static_cast<float>(t)));
  }
  CHECK((k.velocity_mm_per_s() - v_mm_per_s).norm() < 1e-2F);
  CHECK((k.predict_ahead(20) - (p0 + v_mm_per_s * 0.005F * 119.0F)).norm() < 1e-3F);
}

TEST_CASE("rts_smooth_segment handles leading gaps, no data, small scratch and bad arguments") {
  const KalmanParams p = params_for(KalmanOrder::kAcceleration);
  Sequence s = make_sequence(20, 1U, false);
  std::vector<double> scratch(rts_scratch_doubles(s.n));
  std::vector<float> out(3 * s.n, -1.0F);
  std::vector<std::uint8_t> none(s.n, 0);
  CHECK(rts_smooth_segment(p, s.z.data(), none.data(), s.n, out.data(), nullptr, nullptr,
                           RtsScratch{scratch.data(), scratch.size()}) == Status::kNoData);
  CHECK(out[0] == -1.0F);
  CHECK(rts_smooth_segment(p, s.z.data(), nullptr, s.n, out.data(), nullptr, nullptr,
                           RtsScratch{scratch.data(), scratch.size() - 1}) == Status::kTooLarge);
  CHECK(rts_smooth_segment(p, nullptr, nullptr, s.n, out.data(), nullptr, nullptr,
                           RtsScratch{scratch.data(), scratch.size()}) == Status::kInvalidArgument);
  // Leading gap: frames from the first valid one equal the batch solution of that subsequence.
  s.valid[0] = 0;
  s.valid[1] = 0;
  REQUIRE(rts_smooth_segment(p, s.z.data(), s.valid.data(), s.n, out.data(), nullptr, nullptr,
                             RtsScratch{scratch.data(), scratch.size()}) == Status::kOk);
  Sequence sub;
  sub.n = s.n - 2;
  sub.z.assign(s.z.begin() + 6, s.z.end());
  sub.valid.assign(s.valid.begin() + 2, s.valid.end());
  KalmanModel km{};
  REQUIRE(build_kalman_model(p, &km) == Status::kOk);
  const Eigen::MatrixXd x = batch_map(km, sub, sub.n);
  for (std::size_t t = 0; t < sub.n; ++t) {
    for (int c = 0; c < 3; ++c) {
      CHECK(std::abs(static_cast<double>(out[3 * (t + 2) + static_cast<std::size_t>(c)]) -
                     x(static_cast<Eigen::Index>(t) * km.n, c)) < 1e-3);
    }
  }
  // Leading frames are back-extrapolated: close to the data there (smooth signal, 1-2 frames).
  for (int c = 0; c < 3; ++c) {
    CHECK(std::abs(out[static_cast<std::size_t>(c)] - s.z[static_cast<std::size_t>(c)]) < 5.0F);
  }
}
