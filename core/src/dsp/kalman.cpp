// Kalman3 and the shared model (see core/include/core/dsp/kalman.hpp).
#include "core/dsp/kalman.hpp"

#include <cmath>

namespace core::dsp {
namespace {

constexpr double factorial(int k) noexcept {
  double f = 1.0;
  for (int i = 2; i <= k; ++i) {
    f *= static_cast<double>(i);
  }
  return f;
}

bool finite_positive(float v) noexcept {
  return std::isfinite(v) && v > 0.0F;
}

}  // namespace

float default_process_noise(KalmanOrder order) noexcept {
  // Maximum likelihood at r = 1 mm, median over 7 complete real recordings (docs/KALMAN.md).
  switch (order) {
    case KalmanOrder::kVelocity:
      return 1.0e6F;
    case KalmanOrder::kAcceleration:
      return 2.0e9F;
    case KalmanOrder::kJerk:
      return 3.0e12F;
  }
  return 2.0e9F;
}

KalmanParams default_kalman_params(KalmanOrder order, float rate_hz) noexcept {
  KalmanParams p{};
  p.order = order;
  p.dt_s = rate_hz > 0.0F ? 1.0F / rate_hz : 0.005F;
  p.process_noise = default_process_noise(order);
  return p;
}

KalmanMatrix kalman_transition(int n, double dt_s) noexcept {
  KalmanMatrix f = KalmanMatrix::Zero();
  for (int i = 0; i < n; ++i) {
    for (int j = i; j < n; ++j) {
      f(i, j) = std::pow(dt_s, j - i) / factorial(j - i);
    }
  }
  return f;
}

KalmanMatrix kalman_process_covariance(int n, double dt_s, double q) noexcept {
  KalmanMatrix m = KalmanMatrix::Zero();
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const int p = 2 * n - 1 - i - j;
      m(i, j) = q * std::pow(dt_s, p) /
                (factorial(n - 1 - i) * factorial(n - 1 - j) * static_cast<double>(p));
    }
  }
  return m;
}

Status build_kalman_model(const KalmanParams& p, KalmanModel* model) noexcept {
  const int n = state_size(p.order);
  if (model == nullptr || n < 2 || n > kMaxKalmanStates || !finite_positive(p.dt_s) ||
      !finite_positive(p.process_noise) || !finite_positive(p.measurement_noise_mm) ||
      !finite_positive(p.init_velocity_std_mm_per_s) ||
      !finite_positive(p.init_acceleration_std_mm_per_s2) ||
      !finite_positive(p.init_jerk_std_mm_per_s3)) {
    return Status::kInvalidArgument;
  }
  const double dt = static_cast<double>(p.dt_s);
  const double q_frame = static_cast<double>(p.process_noise) * std::pow(dt, 2 * n - 1);
  KalmanModel m{};
  m.n = n;
  m.F = kalman_transition(n, 1.0);
  m.Q = kalman_process_covariance(n, 1.0, q_frame);
  m.r2 = static_cast<double>(p.measurement_noise_mm) * static_cast<double>(p.measurement_noise_mm);
  const double stds[kMaxKalmanStates] = {
      static_cast<double>(p.measurement_noise_mm),
      static_cast<double>(p.init_velocity_std_mm_per_s) * dt,
      static_cast<double>(p.init_acceleration_std_mm_per_s2) * dt * dt,
      static_cast<double>(p.init_jerk_std_mm_per_s3) * dt * dt * dt};
  for (int i = 0; i < n; ++i) {
    m.P0(i, i) = stds[i] * stds[i];
  }
  *model = m;
  return Status::kOk;
}

bool solve_spd4(const KalmanMatrix& a, const KalmanMatrix& b, KalmanMatrix* x) noexcept {
  constexpr int kN = kMaxKalmanStates;
  double l[kN][kN] = {};
  double d[kN] = {};
  double max_diag = 0.0;
  for (int i = 0; i < kN; ++i) {
    max_diag = a(i, i) > max_diag ? a(i, i) : max_diag;
  }
  for (int j = 0; j < kN; ++j) {
    double dj = a(j, j);
    for (int k = 0; k < j; ++k) {
      dj -= l[j][k] * l[j][k] * d[k];
    }
    if (!(dj > 1e-300) || !(dj > 1e-15 * max_diag)) {
      return false;
    }
    d[j] = dj;
    l[j][j] = 1.0;
    for (int i = j + 1; i < kN; ++i) {
      double v = a(i, j);
      for (int k = 0; k < j; ++k) {
        v -= l[i][k] * l[j][k] * d[k];
      }
      l[i][j] = v / dj;
    }
  }
  KalmanMatrix y = b;
  for (int c = 0; c < kN; ++c) {
    for (int i = 0; i < kN; ++i) {  // L y = b
      for (int k = 0; k < i; ++k) {
        y(i, c) -= l[i][k] * y(k, c);
      }
    }
    for (int i = 0; i < kN; ++i) {  // D
      y(i, c) /= d[i];
    }
    for (int i = kN - 1; i >= 0; --i) {  // L' x = y
      for (int k = i + 1; k < kN; ++k) {
        y(i, c) -= l[k][i] * y(k, c);
      }
    }
  }
  *x = y;
  return true;
}

Status Kalman3::configure(const KalmanParams& p) noexcept {
  KalmanModel m{};
  const Status s = build_kalman_model(p, &m);
  if (s != Status::kOk) {
    return s;
  }
  params_ = p;
  model_ = m;
  ready_ = true;
  reset(Vec3f::Zero());
  return Status::kOk;
}

void Kalman3::reset(const Vec3f& pos_mm) noexcept {
  x_.setZero();
  x_.row(0) = pos_mm.cast<double>().transpose();
  P_ = model_.P0;
  innovation_mm_.setZero();
  innovation_var_ = 0.0;
  frames_missing_ = 0;
}

void Kalman3::reset(const Vec3f& pos_mm, const Vec3f& vel_mm_per_s) noexcept {
  reset(pos_mm);
  x_.row(1) = vel_mm_per_s.cast<double>().transpose() * static_cast<double>(params_.dt_s);
}

void Kalman3::predict() noexcept {
  if (!ready_) {
    return;
  }
  x_ = model_.F * x_;
  const KalmanMatrix fp = model_.F * P_;
  P_ = fp * model_.F.transpose() + model_.Q;
}

void Kalman3::update(const Vec3f& z_mm) noexcept {
  if (!ready_) {
    return;
  }
  const double s = P_(0, 0) + model_.r2;
  const Eigen::Matrix<double, kMaxKalmanStates, 1> k = P_.col(0) / s;
  const Eigen::Matrix<double, 1, 3> innov = z_mm.cast<double>().transpose() - x_.row(0);
  x_ += k * innov;
  // Joseph form: keeps P symmetric positive definite where the short form loses the small
  // high-derivative entries of the jerk model to cancellation.
  KalmanMatrix ikh = KalmanMatrix::Identity();
  ikh.col(0) -= k;
  const KalmanMatrix ip = ikh * P_;
  const KalmanMatrix krk = (k * k.transpose()) * model_.r2;
  P_ = ip * ikh.transpose() + krk;
  innovation_mm_ = innov.transpose().cast<float>();
  innovation_var_ = s;
  frames_missing_ = 0;
}

void Kalman3::update_missing() noexcept {
  innovation_mm_.setZero();
  innovation_var_ = 0.0;
  ++frames_missing_;
}

Vec3f Kalman3::position_mm() const noexcept {
  return x_.row(0).transpose().cast<float>();
}

Vec3f Kalman3::velocity_mm_per_s() const noexcept {
  return (x_.row(1).transpose() / static_cast<double>(params_.dt_s)).cast<float>();
}

Vec3f Kalman3::acceleration_mm_per_s2() const noexcept {
  const double dt = static_cast<double>(params_.dt_s);
  return (x_.row(2).transpose() / (dt * dt)).cast<float>();
}

float Kalman3::position_std_mm() const noexcept {
  return static_cast<float>(std::sqrt(P_(0, 0) > 0.0 ? P_(0, 0) : 0.0));
}

float Kalman3::velocity_std_mm_per_s() const noexcept {
  const double v = P_(1, 1) > 0.0 ? P_(1, 1) : 0.0;
  return static_cast<float>(std::sqrt(v) / static_cast<double>(params_.dt_s));
}

Vec3f Kalman3::predict_ahead(int k_frames, float* std_mm) const noexcept {
  const int k = k_frames > 0 ? k_frames : 0;
  const KalmanMatrix f = kalman_transition(model_.n, static_cast<double>(k));
  const KalmanState xk = f * x_;
  if (std_mm != nullptr) {
    const double q_frame = model_.Q(model_.n - 1, model_.n - 1);  // q * 1^1 / 1 in frame units
    const KalmanMatrix fp = f * P_;
    const KalmanMatrix pk =
        fp * f.transpose() + kalman_process_covariance(model_.n, static_cast<double>(k), q_frame);
    *std_mm = static_cast<float>(std::sqrt(pk(0, 0) > 0.0 ? pk(0, 0) : 0.0));
  }
  return xk.row(0).transpose().cast<float>();
}

void Kalman3::set_state(const KalmanState& x, const KalmanMatrix& P) noexcept {
  x_ = x;
  P_ = P;
}

}  // namespace core::dsp
