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

namespace {

// The filter's hot path (the engine runs predict() and update() for every track every frame)
// on the n x n block that is in use, with the structure of F and of I - K H written out.
// Bit-for-bit what the dense 4x4 Eigen products compute: without vectorisation Eigen sums a
// 4-term inner product as (t0 + t1) + (t2 + t3), and every term dropped here is a product
// with an exact zero of F, of I - K H or of the zero-padded states (adding +-0 leaves a
// nonzero sum unchanged; only the sign of an exact zero may differ). Multiplications by the
// exact ones of F and of the identity are left out (exact). Tested against the dense form.

/// (t0 + t1) + (t2 + t3) over the terms k in [lo, hi) (the others are zero).
template <int Lo, int Hi>
double tree_sum(const double (&t)[kMaxKalmanStates]) noexcept {
  constexpr bool k0 = Lo <= 0 && 0 < Hi;
  constexpr bool k1 = Lo <= 1 && 1 < Hi;
  constexpr bool k2 = Lo <= 2 && 2 < Hi;
  constexpr bool k3 = Lo <= 3 && 3 < Hi;
  double left = 0.0;
  if constexpr (k0 && k1) {
    left = t[0] + t[1];
  } else if constexpr (k0) {
    left = t[0];
  } else if constexpr (k1) {
    left = t[1];
  }
  double right = 0.0;
  if constexpr (k2 && k3) {
    right = t[2] + t[3];
  } else if constexpr (k2) {
    right = t[2];
  } else if constexpr (k3) {
    right = t[3];
  }
  if constexpr ((k0 || k1) && (k2 || k3)) {
    return left + right;
  } else if constexpr (k0 || k1) {
    return left;
  } else {
    return right;
  }
}

/// Row I of F v for a column v of n states: sum over k in [I, N) of F(I, k) v(k).
template <int N, int I>
double f_row(const KalmanMatrix& f, const double (&v)[kMaxKalmanStates]) noexcept {
  double t[kMaxKalmanStates] = {};
  t[I] = v[I];  // F(i, i) = 1 exactly
  for (int k = I + 1; k < N; ++k) {
    t[k] = f(I, k) * v[k];
  }
  return tree_sum<I, N>(t);
}

template <int N>
void apply_f(const KalmanMatrix& f, const double (&v)[kMaxKalmanStates],
             double (&out)[kMaxKalmanStates]) noexcept {
  out[0] = f_row<N, 0>(f, v);
  out[1] = f_row<N, 1>(f, v);
  if constexpr (N > 2) {
    out[2] = f_row<N, 2>(f, v);
  }
  if constexpr (N > 3) {
    out[3] = f_row<N, 3>(f, v);
  }
}

/// x = F x, P = (F P) F' + Q on the leading N states.
template <int N>
void predict_n(const KalmanModel& m, KalmanState& x, KalmanMatrix& p) noexcept {
  double v[kMaxKalmanStates] = {};
  double o[kMaxKalmanStates] = {};
  for (int c = 0; c < 3; ++c) {
    for (int k = 0; k < N; ++k) {
      v[k] = x(k, c);
    }
    apply_f<N>(m.F, v, o);
    for (int k = 0; k < N; ++k) {
      x(k, c) = o[k];
    }
  }
  // fp = F P column by column; then row i of fp F' is F applied to row i of fp.
  double fp[kMaxKalmanStates][kMaxKalmanStates] = {};  // fp[i][j]
  for (int j = 0; j < N; ++j) {
    for (int k = 0; k < N; ++k) {
      v[k] = p(k, j);
    }
    apply_f<N>(m.F, v, o);
    for (int i = 0; i < N; ++i) {
      fp[i][j] = o[i];
    }
  }
  for (int i = 0; i < N; ++i) {
    apply_f<N>(m.F, fp[i], o);
    for (int j = 0; j < N; ++j) {
      p(i, j) = o[j] + m.Q(i, j);
    }
  }
}

/// Joseph-form update of the leading N states: A = I - K H is the identity but for column 0
/// (1 - k0, -k1, ...), so row 0 of A P is (1 - k0) P(0, .) and row i > 0 is -k_i P(0, .) +
/// P(i, .); likewise for (A P) A'. Then P = (A P) A' + (K K') r^2.
template <int N>
void joseph_n(const double (&k)[kMaxKalmanStates], double r2, KalmanMatrix& p) noexcept {
  double a0[kMaxKalmanStates] = {};  // column 0 of A
  a0[0] = 1.0 - k[0];
  for (int i = 1; i < N; ++i) {
    a0[i] = 0.0 - k[i];
  }
  double ap[kMaxKalmanStates][kMaxKalmanStates] = {};
  for (int j = 0; j < N; ++j) {
    ap[0][j] = a0[0] * p(0, j);
    for (int i = 1; i < N; ++i) {
      ap[i][j] = a0[i] * p(0, j) + p(i, j);
    }
  }
  for (int i = 0; i < N; ++i) {
    p(i, 0) = ap[i][0] * a0[0] + (k[i] * k[0]) * r2;
    for (int j = 1; j < N; ++j) {
      p(i, j) = (ap[i][0] * a0[j] + ap[i][j]) + (k[i] * k[j]) * r2;
    }
  }
}

}  // namespace

void Kalman3::predict() noexcept {
  if (!ready_) {
    return;
  }
  switch (model_.n) {
    case 2:
      predict_n<2>(model_, x_, P_);
      break;
    case 3:
      predict_n<3>(model_, x_, P_);
      break;
    default:
      predict_n<4>(model_, x_, P_);
      break;
  }
}

void Kalman3::update(const Vec3f& z_mm) noexcept {
  if (!ready_) {
    return;
  }
  const int n = model_.n;
  const double s = P_(0, 0) + model_.r2;
  double k[kMaxKalmanStates] = {};
  for (int i = 0; i < n; ++i) {
    k[i] = P_(i, 0) / s;
  }
  double innov[3] = {};
  for (int c = 0; c < 3; ++c) {
    innov[c] = static_cast<double>(z_mm(c)) - x_(0, c);
    for (int i = 0; i < n; ++i) {
      x_(i, c) += k[i] * innov[c];
    }
  }
  // Joseph form: keeps P symmetric positive definite where the short form loses the small
  // high-derivative entries of the jerk model to cancellation.
  switch (n) {
    case 2:
      joseph_n<2>(k, model_.r2, P_);
      break;
    case 3:
      joseph_n<3>(k, model_.r2, P_);
      break;
    default:
      joseph_n<4>(k, model_.r2, P_);
      break;
  }
  innovation_mm_ = Vec3f(static_cast<float>(innov[0]), static_cast<float>(innov[1]),
                         static_cast<float>(innov[2]));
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
