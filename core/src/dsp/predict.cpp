// Average-velocity and polynomial extrapolation (see core/include/core/dsp/predict.hpp).
#include "core/dsp/predict.hpp"

namespace core::dsp {

Status AverageVelocityPredictor::configure(const AverageVelocityParams& p) noexcept {
  if (p.n_diffs < 1 || p.n_diffs > kMaxPredictorHistory - 1) {
    return Status::kInvalidArgument;
  }
  if (p.smooth) {
    KalmanModel m{};
    if (p.smooth_frames < 2 || p.smooth_frames > kMaxPredictorHistory ||
        build_kalman_model(p.smoother, &m) != Status::kOk) {
      return Status::kInvalidArgument;
    }
  }
  params_ = p;
  reset();
  return Status::kOk;
}

void AverageVelocityPredictor::reset() noexcept {
  head_ = -1;
  count_ = 0;
  anchor_mm_.setZero();
  vel_mm_per_frame_.setZero();
  frozen_ = false;
}

void AverageVelocityPredictor::push(const Vec3f& pos_mm) noexcept {
  head_ = (head_ + 1) % kMaxPredictorHistory;
  ring_[static_cast<std::size_t>(head_)] = pos_mm;
  if (count_ < kMaxPredictorHistory) {
    ++count_;
  }
  frozen_ = false;
}

const Vec3f& AverageVelocityPredictor::history(int age) const noexcept {
  const int idx = (head_ - age + 2 * kMaxPredictorHistory) % kMaxPredictorHistory;
  return ring_[static_cast<std::size_t>(idx)];
}

Status AverageVelocityPredictor::freeze(RtsScratch scratch) noexcept {
  if (count_ == 0) {
    return Status::kNoData;
  }
  const int used_frames = params_.smooth
                              ? (count_ < params_.smooth_frames ? count_ : params_.smooth_frames)
                              : (count_ < params_.n_diffs + 1 ? count_ : params_.n_diffs + 1);
  std::array<Vec3f, kMaxPredictorHistory> seq;
  seq.fill(Vec3f::Zero());  // Eigen leaves Vec3f uninitialised; GCC -O3 warns otherwise
  for (int i = 0; i < used_frames; ++i) {
    seq[static_cast<std::size_t>(i)] = history(used_frames - 1 - i);
  }
  if (params_.smooth && used_frames >= 2) {
    if (scratch.data == nullptr ||
        scratch.doubles < rts_scratch_doubles(static_cast<std::size_t>(used_frames))) {
      return Status::kTooLarge;
    }
    // Vec3f is three packed floats: the array is the n x 3 layout the smoother takes.
    float* flat = seq[0].data();
    const Status s =
        rts_smooth_segment(params_.smoother, flat, nullptr, static_cast<std::size_t>(used_frames),
                           flat, nullptr, nullptr, scratch);
    if (s != Status::kOk) {
      return s;
    }
  }
  anchor_mm_ = seq[static_cast<std::size_t>(used_frames - 1)];
  vel_mm_per_frame_ = average_velocity_mm_per_frame(seq.data(), used_frames, params_.n_diffs);
  frozen_ = true;
  return Status::kOk;
}

Vec3f AverageVelocityPredictor::predict(int k_frames_ahead) const noexcept {
  return anchor_mm_ + static_cast<float>(k_frames_ahead) * vel_mm_per_frame_;
}

Vec3f average_velocity_mm_per_frame(const Vec3f* positions_oldest_first, int count,
                                    int n_diffs) noexcept {
  if (positions_oldest_first == nullptr || count < 2 || n_diffs < 1) {
    return Vec3f::Zero();
  }
  const int n = n_diffs < count - 1 ? n_diffs : count - 1;
  // The mean of n consecutive differences telescopes to (newest - oldest) / n.
  const Vec3f d = positions_oldest_first[count - 1] - positions_oldest_first[count - 1 - n];
  return d / static_cast<float>(n);
}

Status polynomial_extrapolate(const Vec3f* positions_oldest_first, int count, int fit_frames,
                              int degree, int k_frames_ahead, Vec3f* out_mm) noexcept {
  if (positions_oldest_first == nullptr || out_mm == nullptr || degree < 0 || degree > 3 ||
      fit_frames < degree + 1 || fit_frames > count) {
    return Status::kInvalidArgument;
  }
  // Time relative to the newest frame, scaled by the window so the normal equations stay
  // well conditioned: tau = (t - t_newest) / fit_frames in (-1, 0].
  using Mat4 = Eigen::Matrix<double, 4, 4>;
  using Mat43 = Eigen::Matrix<double, 4, 3>;
  Mat4 ata = Mat4::Zero();
  Mat43 atb = Mat43::Zero();
  const int m = degree + 1;
  const double scale = static_cast<double>(fit_frames);
  for (int i = 0; i < fit_frames; ++i) {
    const Vec3f& p = positions_oldest_first[count - fit_frames + i];
    const double tau = static_cast<double>(i - (fit_frames - 1)) / scale;
    Eigen::Matrix<double, 4, 1> row = Eigen::Matrix<double, 4, 1>::Zero();
    double pw = 1.0;
    for (int j = 0; j < m; ++j) {
      row(j) = pw;
      pw *= tau;
    }
    ata += row * row.transpose();
    atb += row * p.cast<double>().transpose();
  }
  for (int j = m; j < 4; ++j) {
    ata(j, j) = 1.0;
  }
  KalmanMatrix rhs = KalmanMatrix::Zero();
  rhs.leftCols(3) = atb;
  KalmanMatrix sol = KalmanMatrix::Zero();
  if (!solve_spd4(ata, rhs, &sol)) {
    return Status::kNoData;
  }
  const Mat43 coef = sol.leftCols(3);
  const double tau_k = static_cast<double>(k_frames_ahead) / scale;
  Eigen::Matrix<double, 1, 4> basis = Eigen::Matrix<double, 1, 4>::Zero();
  double pw = 1.0;
  for (int j = 0; j < m; ++j) {
    basis(j) = pw;
    pw *= tau_k;
  }
  *out_mm = (basis * coef).transpose().cast<float>();
  return Status::kOk;
}

}  // namespace core::dsp
