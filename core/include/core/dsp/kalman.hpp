// Kalman3: a streaming Kalman filter for one marker (three coordinates x, y, z) with a
// constant-velocity, constant-acceleration or constant-jerk model (the study's orders 2, 3, 4).
// Callers: the real-time engine (per marker: smoothing, prediction while hidden, gating), the
// fixed-lag and whole-segment RTS smoothers (rts.hpp), the predictors (predict.hpp), host tools.
// Cost: O(1) per frame: predict() and update() work on the used m x m block with the structure of
// F and of the Joseph form written out (bit-for-bit the dense 4x4 products; no heap, no
// exceptions).
// Units: positions mm, velocity mm/s, acceleration mm/s^2, jerk mm/s^3, time s.
//
// Model, per coordinate, state s = [p, p', p'', p'''] truncated to `order` entries: the highest
// derivative is driven by continuous white noise of spectral density q (process_noise), the
// exact discretisation over dt gives F (Taylor polynomial) and Q_ij = q dt^(2m-1-i-j) /
// ((m-1-i)! (m-1-j)! (2m-1-i-j)) with m = order. Measurements z = p + v, v ~ N(0, r^2) with
// r = measurement_noise_mm. The three coordinates share one covariance (same model, same
// missing pattern), so the filter keeps one m x m covariance and a m x 3 state.
// Internally double, and in frame units (time unit = one frame, so derivative i is in
// mm / frame^i): float32 loses the small covariance increments at 200 Hz, and seconds would
// spread the covariance over 12 decades for order 4. The accessors convert to seconds.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "core/status.hpp"
#include "core/types.hpp"

namespace core::dsp {

/// Model order = number of states per coordinate (study's naming: 2, 3, 4).
enum class KalmanOrder : std::uint8_t {
  kVelocity = 2,      // constant velocity, white acceleration
  kAcceleration = 3,  // constant acceleration, white jerk (study's recommendation)
  kJerk = 4,          // constant jerk, white snap
};

/// States per coordinate for an order (2, 3 or 4).
[[nodiscard]] constexpr int state_size(KalmanOrder o) noexcept {
  return static_cast<int>(o);
}

/// Largest state size; matrices are always 4x4 with unused states held at exactly zero.
inline constexpr int kMaxKalmanStates = 4;

using KalmanMatrix = Eigen::Matrix<double, kMaxKalmanStates, kMaxKalmanStates>;
/// Column c = coordinate (x, y, z); row i = i-th derivative in frame units (mm / frame^i).
using KalmanState = Eigen::Matrix<double, kMaxKalmanStates, 3>;

struct KalmanParams {
  KalmanOrder order = KalmanOrder::kAcceleration;
  /// Frame period (s); 0.005 at 200 Hz.
  float dt_s = 0.005F;
  /// Spectral density q of the white noise that drives the highest derivative, in
  /// mm^2 / s^(2m-1) (m = order): mm^2/s^3 (order 2), mm^2/s^5 (order 3), mm^2/s^7 (order 4).
  /// Defaults are the values measured on real recordings (docs/KALMAN.md) for order 3.
  float process_noise = 2.0e9F;
  /// Measurement noise standard deviation per coordinate (mm).
  float measurement_noise_mm = 1.0F;
  /// Prior standard deviations of the derivatives at reset (position prior = measurement noise).
  float init_velocity_std_mm_per_s = 2000.0F;
  float init_acceleration_std_mm_per_s2 = 4.0e4F;
  float init_jerk_std_mm_per_s3 = 1.0e6F;
};

/// Recommended process noise q for an order (measured, docs/KALMAN.md), in the units above.
[[nodiscard]] float default_process_noise(KalmanOrder order) noexcept;

/// Default parameters for an order at a frame rate (q from default_process_noise()).
[[nodiscard]] KalmanParams default_kalman_params(KalmanOrder order, float rate_hz) noexcept;

/// The discretised model in frame units (dt = 1 frame, q scaled by dt_s^(2m-1), prior stds by
/// dt_s^i), shared by the filter and the smoothers (and exposed for tests).
struct KalmanModel {
  int n = 3;                               // states per coordinate
  KalmanMatrix F = KalmanMatrix::Zero();   // transition over one frame
  KalmanMatrix Q = KalmanMatrix::Zero();   // process covariance over one frame
  KalmanMatrix P0 = KalmanMatrix::Zero();  // prior covariance at reset
  double r2 = 1.0;                         // measurement variance (mm^2)
};

/// Transition over dt for n states (Taylor polynomial); unused rows/columns zero.
[[nodiscard]] KalmanMatrix kalman_transition(int n, double dt_s) noexcept;
/// Exact discretised process covariance over dt for n states and spectral density q.
[[nodiscard]] KalmanMatrix kalman_process_covariance(int n, double dt_s, double q) noexcept;

/// Checks the parameters (order 2..4, dt > 0, q > 0, r > 0, priors > 0, all finite) and builds
/// the model; kInvalidArgument otherwise (model untouched).
[[nodiscard]] Status build_kalman_model(const KalmanParams& p, KalmanModel* model) noexcept;

/// Solves A X = B for a symmetric positive definite 4x4 A (LDL', no pivoting, no heap: Eigen's
/// LDLT with a matrix right-hand side pulls in its blocked solver, which references malloc).
/// Callers pad unused states with ones on the diagonal. False (x untouched) when A is not
/// numerically positive definite (a pivot <= 1e-300 or below 1e-15 of the largest diagonal).
[[nodiscard]] bool solve_spd4(const KalmanMatrix& a, const KalmanMatrix& b,
                              KalmanMatrix* x) noexcept;

class Kalman3 {
 public:
  /// Not configured: configure() must succeed before use (until then every call is a no-op
  /// and ready() is false).
  Kalman3() = default;

  /// Sets the model; kInvalidArgument for bad parameters (nothing changes). Also resets to 0.
  [[nodiscard]] Status configure(const KalmanParams& p) noexcept;
  [[nodiscard]] bool ready() const noexcept { return ready_; }
  [[nodiscard]] const KalmanParams& params() const noexcept { return params_; }
  [[nodiscard]] const KalmanModel& model() const noexcept { return model_; }

  /// Starts a new track at the current frame: position = pos_mm (treated as this frame's
  /// measurement, prior variance r^2), derivatives zero with the prior std of KalmanParams.
  void reset(const Vec3f& pos_mm) noexcept;
  /// As reset(pos), with a known velocity (e.g. from the predictor); its prior std is unchanged.
  void reset(const Vec3f& pos_mm, const Vec3f& vel_mm_per_s) noexcept;

  /// Time update: advances the state one frame (x = F x, P = F P F' + Q).
  void predict() noexcept;
  /// Measurement update of the current (predicted) frame with z (mm).
  void update(const Vec3f& z_mm) noexcept;
  /// No measurement this frame: nothing to update; counts the frames missed in a row.
  void update_missing() noexcept;
  /// One frame: predict() then update(z) / update_missing().
  void step(const Vec3f& z_mm) noexcept {
    predict();
    update(z_mm);
  }
  void step_missing() noexcept {
    predict();
    update_missing();
  }

  [[nodiscard]] Vec3f position_mm() const noexcept;
  [[nodiscard]] Vec3f velocity_mm_per_s() const noexcept;
  /// Zero for order 2.
  [[nodiscard]] Vec3f acceleration_mm_per_s2() const noexcept;
  /// Expected position error of the current estimate, 1 sigma per coordinate (sqrt P00), mm.
  [[nodiscard]] float position_std_mm() const noexcept;
  /// Expected velocity error, 1 sigma per coordinate, mm/s.
  [[nodiscard]] float velocity_std_mm_per_s() const noexcept;
  /// Innovation of the last update(): z - predicted position (mm); zero after reset/missing.
  [[nodiscard]] Vec3f last_innovation_mm() const noexcept { return innovation_mm_; }
  /// Innovation variance (P00 + r^2) of the last update() (mm^2), for gating and likelihood.
  [[nodiscard]] double last_innovation_variance_mm2() const noexcept { return innovation_var_; }
  /// Frames predicted without a measurement since the last update()/reset().
  [[nodiscard]] int frames_missing() const noexcept { return frames_missing_; }

  /// Prediction k frames ahead of the current estimate (k >= 0), without changing the filter.
  /// O(1): the discretisation is exact, so k frames = one step of k*dt. std_mm (optional)
  /// receives the expected error (1 sigma per coordinate), which grows with k.
  [[nodiscard]] Vec3f predict_ahead(int k_frames, float* std_mm = nullptr) const noexcept;

  /// Full state (m x 3 used) and covariance (m x m used), frame units, for smoothers and tests.
  [[nodiscard]] const KalmanState& state() const noexcept { return x_; }
  [[nodiscard]] const KalmanMatrix& covariance() const noexcept { return P_; }
  /// Overwrites state and covariance (for smoothers that restart from a stored state).
  void set_state(const KalmanState& x, const KalmanMatrix& P) noexcept;

 private:
  KalmanParams params_{};
  KalmanModel model_{};
  KalmanState x_ = KalmanState::Zero();
  KalmanMatrix P_ = KalmanMatrix::Zero();
  Vec3f innovation_mm_ = Vec3f::Zero();
  double innovation_var_ = 0.0;
  int frames_missing_ = 0;
  bool ready_ = false;
};

}  // namespace core::dsp
