// Fixed-lag and whole-segment RTS smoothers (see core/include/core/dsp/rts.hpp).
#include "core/dsp/rts.hpp"

#include <cmath>

namespace core::dsp {
namespace {

// RTS gain C = Pf F' Pp^-1 over the used n x n block. The unused states are zero in every matrix,
// so Pp is padded with ones on the unused diagonal to keep the fixed 4x4 solve regular.
KalmanMatrix rts_gain(const KalmanModel& m, const KalmanMatrix& pf,
                      const KalmanMatrix& pp) noexcept {
  KalmanMatrix padded = pp;
  for (int i = m.n; i < kMaxKalmanStates; ++i) {
    padded(i, i) = 1.0;
  }
  const KalmanMatrix fpf = m.F * pf;       // (Pf F')' since Pf is symmetric
  KalmanMatrix ct = KalmanMatrix::Zero();  // C' = Pp^-1 F Pf
  if (!solve_spd4(padded, fpf, &ct)) {
    return KalmanMatrix::Zero();  // no usable gain: the smoothed state falls back to the filter's
  }
  return ct.transpose();
}

float std_of(double var) noexcept {
  return static_cast<float>(std::sqrt(var > 0.0 ? var : 0.0));
}

}  // namespace

namespace detail {

Status FixedLagCore::configure(const KalmanParams& p, int cap) noexcept {
  if (cap < 2 || cap > kMaxRtsWindow) {
    return Status::kInvalidArgument;
  }
  const Status s = filter.configure(p);
  if (s != Status::kOk) {
    return s;
  }
  capacity = cap;
  head = -1;
  count = 0;
  return Status::kOk;
}

void FixedLagCore::reset(RtsSlot* ring, const Vec3f& pos_mm) noexcept {
  if (!filter.ready()) {
    return;
  }
  filter.reset(pos_mm);
  head = 0;
  count = 1;
  RtsSlot& s = ring[0];
  s.xf = filter.state();
  s.xp = s.xf;
  s.Pf = filter.covariance();
  s.Pp = s.Pf;
  s.C.setZero();
  s.measured = true;
}

void FixedLagCore::step(RtsSlot* ring, const Vec3f* z_mm) noexcept {
  if (!filter.ready()) {
    return;
  }
  if (count == 0) {
    if (z_mm != nullptr) {
      reset(ring, *z_mm);
    }
    return;
  }
  filter.predict();
  RtsSlot& prev = ring[head];
  const int next = (head + 1) % capacity;
  RtsSlot& s = ring[next];
  s.xp = filter.state();
  s.Pp = filter.covariance();
  prev.C = rts_gain(filter.model(), prev.Pf, s.Pp);
  if (z_mm != nullptr) {
    filter.update(*z_mm);
  } else {
    filter.update_missing();
  }
  s.xf = filter.state();
  s.Pf = filter.covariance();
  s.C.setZero();
  s.measured = z_mm != nullptr;
  head = next;
  if (count < capacity) {
    ++count;
  }
}

Status FixedLagCore::smoothed(const RtsSlot* ring, int lag, Vec3f* pos_mm, Vec3f* vel_mm_per_s,
                              float* std_mm) const noexcept {
  if (lag < 0 || lag >= count) {
    return Status::kInvalidArgument;
  }
  int idx = head;
  KalmanState xs = ring[idx].xf;
  KalmanMatrix ps = ring[idx].Pf;
  const bool want_cov = std_mm != nullptr;
  for (int l = 0; l < lag; ++l) {
    const int older = (idx + capacity - 1) % capacity;
    const RtsSlot& o = ring[older];
    const RtsSlot& nx = ring[idx];
    const KalmanState dx = xs - nx.xp;
    xs = o.xf + o.C * dx;
    if (want_cov) {
      const KalmanMatrix dp = ps - nx.Pp;
      const KalmanMatrix cdp = o.C * dp;
      ps = o.Pf + cdp * o.C.transpose();
    }
    idx = older;
  }
  if (pos_mm != nullptr) {
    *pos_mm = xs.row(0).transpose().cast<float>();
  }
  if (vel_mm_per_s != nullptr) {
    *vel_mm_per_s =
        (xs.row(1).transpose() / static_cast<double>(filter.params().dt_s)).cast<float>();
  }
  if (want_cov) {
    *std_mm = std_of(ps(0, 0));
  }
  return Status::kOk;
}

}  // namespace detail

namespace {
constexpr std::size_t kStateDoubles = 12;
constexpr std::size_t kMatDoubles = 16;
// Scratch layout per frame: xf | xp | Pf | Pp (column-major Eigen maps).
using StateMap = Eigen::Map<KalmanState>;
using MatMap = Eigen::Map<KalmanMatrix>;
}  // namespace

Status rts_smooth_segment(const KalmanParams& params, const float* z_mm, const std::uint8_t* valid,
                          std::size_t n, float* out_mm, float* out_vel_mm_per_s, float* out_std_mm,
                          RtsScratch scratch) noexcept {
  if (z_mm == nullptr || out_mm == nullptr) {
    return Status::kInvalidArgument;
  }
  KalmanModel m{};
  if (build_kalman_model(params, &m) != Status::kOk) {
    return Status::kInvalidArgument;
  }
  if (scratch.data == nullptr || scratch.doubles < rts_scratch_doubles(n)) {
    return n == 0 ? Status::kNoData : Status::kTooLarge;
  }
  auto is_valid = [&](std::size_t t) { return valid == nullptr || valid[t] != 0; };
  std::size_t first = n;
  for (std::size_t t = 0; t < n; ++t) {
    if (is_valid(t)) {
      first = t;
      break;
    }
  }
  if (first == n) {
    return Status::kNoData;
  }
  double* xf_base = scratch.data;
  double* xp_base = xf_base + n * kStateDoubles;
  double* pf_base = xp_base + n * kStateDoubles;
  double* pp_base = pf_base + n * kMatDoubles;
  auto xf = [&](std::size_t t) { return StateMap(xf_base + t * kStateDoubles); };
  auto xp = [&](std::size_t t) { return StateMap(xp_base + t * kStateDoubles); };
  auto pf = [&](std::size_t t) { return MatMap(pf_base + t * kMatDoubles); };
  auto pp = [&](std::size_t t) { return MatMap(pp_base + t * kMatDoubles); };

  // Forward pass from the first valid frame (its measurement is the prior mean, as reset()).
  KalmanState x = KalmanState::Zero();
  for (int c = 0; c < 3; ++c) {
    x(0, c) = static_cast<double>(z_mm[3 * first + static_cast<std::size_t>(c)]);
  }
  KalmanMatrix p = m.P0;
  xp(first) = x;
  pp(first) = p;
  xf(first) = x;
  pf(first) = p;
  for (std::size_t t = first + 1; t < n; ++t) {
    x = m.F * x;
    const KalmanMatrix fp = m.F * p;
    p = fp * m.F.transpose() + m.Q;
    xp(t) = x;
    pp(t) = p;
    if (is_valid(t)) {
      const double s = p(0, 0) + m.r2;
      const Eigen::Matrix<double, kMaxKalmanStates, 1> k = p.col(0) / s;
      Eigen::Matrix<double, 1, 3> innov;
      for (int c = 0; c < 3; ++c) {
        innov(0, c) = static_cast<double>(z_mm[3 * t + static_cast<std::size_t>(c)]) - x(0, c);
      }
      x += k * innov;
      const KalmanMatrix dp = k * p.row(0);
      p -= dp;
      const KalmanMatrix sym = 0.5 * (p + p.transpose());
      p = sym;
    }
    xf(t) = x;
    pf(t) = p;
  }

  // Backward pass. xs/ps hold the smoothed state of frame t+1.
  const double dt = static_cast<double>(params.dt_s);
  KalmanState xs = xf(n - 1);
  KalmanMatrix ps = pf(n - 1);
  auto emit = [&](std::size_t t, const KalmanState& xv, const KalmanMatrix& pv) {
    for (int c = 0; c < 3; ++c) {
      out_mm[3 * t + static_cast<std::size_t>(c)] = static_cast<float>(xv(0, c));
      if (out_vel_mm_per_s != nullptr) {
        out_vel_mm_per_s[3 * t + static_cast<std::size_t>(c)] = static_cast<float>(xv(1, c) / dt);
      }
    }
    if (out_std_mm != nullptr) {
      out_std_mm[t] = std_of(pv(0, 0));
    }
  };
  emit(n - 1, xs, ps);
  const bool want_cov = out_std_mm != nullptr;
  for (std::size_t t = n - 1; t > first; --t) {
    const std::size_t u = t - 1;
    const KalmanMatrix pfu = pf(u);
    const KalmanMatrix ppt = pp(t);
    const KalmanMatrix c = rts_gain(m, pfu, ppt);
    const KalmanState dx = xs - xp(t);
    const KalmanState xsu = xf(u) + c * dx;
    xs = xsu;
    if (want_cov) {
      const KalmanMatrix dpm = ps - ppt;
      const KalmanMatrix cdp = c * dpm;
      const KalmanMatrix psu = pfu + cdp * c.transpose();
      ps = psu;
    }
    emit(u, xs, ps);
  }
  // Frames before the first valid one: back-extrapolation of the smoothed first state.
  for (std::size_t t = 0; t < first; ++t) {
    const double k = static_cast<double>(first - t);
    const KalmanMatrix fb = kalman_transition(m.n, -k);
    const KalmanState xb = fb * xs;
    KalmanMatrix pb = KalmanMatrix::Zero();
    if (want_cov) {
      const KalmanMatrix fps = fb * ps;
      pb = fps * fb.transpose() + kalman_process_covariance(m.n, k, m.Q(m.n - 1, m.n - 1));
    }
    emit(t, xb, pb);
  }
  return Status::kOk;
}

}  // namespace core::dsp
