// Interpolants ported from SciPy 1.10 (PchipInterpolator._find_derivatives / _edge_case,
// CubicSpline.__init__, CubicHermiteSpline -> PPoly evaluation) so that golden vectors match.
#include "core/dsp/interpolate.hpp"

#include <algorithm>
#include <cmath>

namespace core::dsp {
namespace {

double sign(double v) noexcept {
  return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
}

// PPoly's interval: t[i] <= x < t[i+1], clamped to the first/last piece.
std::size_t find_interval(const double* t, std::size_t n, double x) noexcept {
  if (x < t[1]) {
    return 0;
  }
  if (x >= t[n - 2]) {
    return n - 2;
  }
  std::size_t lo = 1;
  std::size_t hi = n - 2;  // t[lo] <= x < t[hi]
  while (hi - lo > 1) {
    const std::size_t mid = (lo + hi) / 2;
    if (t[mid] <= x) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return lo;
}

Status check_knots(const double* t, const double* y, std::size_t n) noexcept {
  if (t == nullptr || y == nullptr || n < 2 || n > kMaxKnots) {
    return Status::kInvalidArgument;
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(y[i]) || (i > 0 && !(t[i] > t[i - 1]))) {
      return Status::kInvalidArgument;
    }
  }
  return Status::kOk;
}

// PchipInterpolator._edge_case.
double pchip_edge(double h0, double h1, double m0, double m1) noexcept {
  double d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
  if (sign(d) != sign(m0)) {
    d = 0.0;
  } else if (sign(m0) != sign(m1) && std::abs(d) > 3.0 * std::abs(m0)) {
    d = 3.0 * m0;
  }
  return d;
}

// Slope at t0 of a least-squares polynomial of `degree` (0..2) through (t[i], y[i]), i < k.
double lsq_slope_at(const double* t, const double* y, std::size_t k, double t0, int degree,
                    double fallback) noexcept {
  if (k < 2) {
    return fallback;
  }
  degree = std::min<int>(degree, static_cast<int>(k) - 1);
  double span = 0.0;
  for (std::size_t i = 0; i < k; ++i) {
    span = std::max(span, std::abs(t[i] - t0));
  }
  if (!(span > 0.0)) {
    return fallback;
  }
  // u = (t - t0) / span in [-1, 1]; fit y = a0 + a1 u + a2 u^2; slope at t0 = a1 / span.
  double s[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
  double r[3] = {0.0, 0.0, 0.0};
  for (std::size_t i = 0; i < k; ++i) {
    const double u = (t[i] - t0) / span;
    double up = 1.0;
    for (int e = 0; e < 5; ++e) {
      s[e] += up;
      if (e < 3) {
        r[e] += up * y[i];
      }
      up *= u;
    }
  }
  if (degree <= 1) {
    const double det = s[0] * s[2] - s[1] * s[1];
    if (det == 0.0) {
      return fallback;
    }
    return (s[0] * r[1] - s[1] * r[0]) / det / span;
  }
  const double m00 = s[0], m01 = s[1], m02 = s[2], m11 = s[2], m12 = s[3], m22 = s[4];
  const double det =
      m00 * (m11 * m22 - m12 * m12) - m01 * (m01 * m22 - m12 * m02) + m02 * (m01 * m12 - m11 * m02);
  if (det == 0.0) {
    return lsq_slope_at(t, y, k, t0, 1, fallback);
  }
  const double a1 = (m00 * (r[1] * m22 - m12 * r[2]) - r[0] * (m01 * m22 - m12 * m02) +
                     m02 * (m01 * r[2] - r[1] * m02)) /
                    det;
  return a1 / span;
}

}  // namespace

const char* to_string(InterpMethod m) noexcept {
  switch (m) {
    case InterpMethod::kLinear:
      return "linear";
    case InterpMethod::kPchip:
      return "pchip";
    case InterpMethod::kSplineNotAKnot:
      return "spline";
    case InterpMethod::kSplineNatural:
      return "spline-natural";
    case InterpMethod::kHermite:
      return "hermite";
  }
  return "?";
}

void eval_hermite(const double* t, const double* y, const double* d, std::size_t n,
                  const double* tq, double* yq, std::size_t nq) noexcept {
  for (std::size_t q = 0; q < nq; ++q) {
    const std::size_t i = find_interval(t, n, tq[q]);
    // CubicHermiteSpline's PPoly coefficients of piece i.
    const double dx = t[i + 1] - t[i];
    const double slope = (y[i + 1] - y[i]) / dx;
    const double tt = (d[i] + d[i + 1] - 2.0 * slope) / dx;
    const double c0 = tt / dx;
    const double c1 = (slope - d[i]) / dx - tt;
    const double c2 = d[i];
    const double c3 = y[i];
    const double s = tq[q] - t[i];
    yq[q] = ((c0 * s + c1) * s + c2) * s + c3;
  }
}

Status pchip_slopes(const double* t, const double* y, std::size_t n, double* d) noexcept {
  const Status st = check_knots(t, y, n);
  if (st != Status::kOk || d == nullptr) {
    return Status::kInvalidArgument;
  }
  if (n == 2) {
    const double m = (y[1] - y[0]) / (t[1] - t[0]);
    d[0] = m;
    d[1] = m;
    return Status::kOk;
  }
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double h0 = t[k] - t[k - 1];
    const double h1 = t[k + 1] - t[k];
    const double m0 = (y[k] - y[k - 1]) / h0;
    const double m1 = (y[k + 1] - y[k]) / h1;
    if (sign(m1) != sign(m0) || m1 == 0.0 || m0 == 0.0) {
      d[k] = 0.0;
    } else {
      // Weighted harmonic mean (Fritsch-Carlson as in SciPy).
      const double w1 = 2.0 * h1 + h0;
      const double w2 = h1 + 2.0 * h0;
      const double whmean = (w1 / m0 + w2 / m1) / (w1 + w2);
      d[k] = 1.0 / whmean;
    }
  }
  const double h0 = t[1] - t[0];
  const double h1 = t[2] - t[1];
  d[0] = pchip_edge(h0, h1, (y[1] - y[0]) / h0, (y[2] - y[1]) / h1);
  const double hl = t[n - 1] - t[n - 2];
  const double hl2 = t[n - 2] - t[n - 3];
  d[n - 1] = pchip_edge(hl, hl2, (y[n - 1] - y[n - 2]) / hl, (y[n - 2] - y[n - 3]) / hl2);
  return Status::kOk;
}

Status spline_slopes(const double* t, const double* y, std::size_t n, bool natural, double* d,
                     double* scratch, std::size_t scratch_len) noexcept {
  const Status st = check_knots(t, y, n);
  if (st != Status::kOk || d == nullptr) {
    return Status::kInvalidArgument;
  }
  if (!natural && n == 2) {
    const double m = (y[1] - y[0]) / (t[1] - t[0]);
    d[0] = m;
    d[1] = m;
    return Status::kOk;
  }
  const double dx0 = t[1] - t[0];
  const double sl0 = (y[1] - y[0]) / dx0;
  if (!natural && n == 3) {
    // The parabola through three points: SciPy's 3x3 system
    // [1 1 0; dx1 2(dx0+dx1) dx0; 0 1 1] s = [2 m0; 3(dx0 m1 + dx1 m0); 2 m1], solved directly.
    const double dx1 = t[2] - t[1];
    const double sl1 = (y[2] - y[1]) / dx1;
    const double b0 = 2.0 * sl0;
    const double b1 = 3.0 * (dx0 * sl1 + dx1 * sl0);
    const double b2 = 2.0 * sl1;
    // s0 = b0 - s1, s2 = b2 - s1: dx1 (b0 - s1) + 2 (dx0 + dx1) s1 + dx0 (b2 - s1) = b1.
    const double s1 = (b1 - dx1 * b0 - dx0 * b2) / (2.0 * (dx0 + dx1) - dx1 - dx0);
    d[0] = b0 - s1;
    d[1] = s1;
    d[2] = b2 - s1;
    return Status::kOk;
  }
  if (scratch == nullptr || scratch_len < 4 * n) {
    return Status::kTooLarge;
  }
  double* lower = scratch;          // lower[i]: coefficient of s[i-1] in row i
  double* diag = scratch + n;       // diag[i]: coefficient of s[i]
  double* upper = scratch + 2 * n;  // upper[i]: coefficient of s[i+1]
  double* rhs = scratch + 3 * n;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const double dxa = t[i] - t[i - 1];
    const double dxb = t[i + 1] - t[i];
    const double sa = (y[i] - y[i - 1]) / dxa;
    const double sb = (y[i + 1] - y[i]) / dxb;
    lower[i] = dxb;
    diag[i] = 2.0 * (dxa + dxb);
    upper[i] = dxa;
    rhs[i] = 3.0 * (dxb * sa + dxa * sb);
  }
  const double dxl = t[n - 1] - t[n - 2];
  const double sll = (y[n - 1] - y[n - 2]) / dxl;
  lower[0] = 0.0;
  upper[n - 1] = 0.0;
  if (natural) {
    diag[0] = 2.0 * dx0;
    upper[0] = dx0;
    rhs[0] = 3.0 * (y[1] - y[0]);
    diag[n - 1] = 2.0 * dxl;
    lower[n - 1] = dxl;
    rhs[n - 1] = 3.0 * (y[n - 1] - y[n - 2]);
  } else {
    const double dx1 = t[2] - t[1];
    const double sl1 = (y[2] - y[1]) / dx1;
    const double dd = t[2] - t[0];
    diag[0] = dx1;
    upper[0] = dd;
    rhs[0] = ((dx0 + 2.0 * dd) * dx1 * sl0 + dx0 * dx0 * sl1) / dd;
    const double dxl2 = t[n - 2] - t[n - 3];
    const double sll2 = (y[n - 2] - y[n - 3]) / dxl2;
    const double de = t[n - 1] - t[n - 3];
    diag[n - 1] = dxl2;
    lower[n - 1] = de;
    rhs[n - 1] = (dxl * dxl * sll2 + (2.0 * de + dxl) * dxl2 * sll) / de;
  }
  // Thomas algorithm (forward elimination, back substitution), in place.
  for (std::size_t i = 1; i < n; ++i) {
    if (diag[i - 1] == 0.0) {
      return Status::kInvalidArgument;
    }
    const double m = lower[i] / diag[i - 1];
    diag[i] -= m * upper[i - 1];
    rhs[i] -= m * rhs[i - 1];
  }
  if (diag[n - 1] == 0.0) {
    return Status::kInvalidArgument;
  }
  d[n - 1] = rhs[n - 1] / diag[n - 1];
  for (std::size_t i = n - 1; i-- > 0;) {
    d[i] = (rhs[i] - upper[i] * d[i + 1]) / diag[i];
  }
  return Status::kOk;
}

Status interpolate(InterpMethod method, const double* t, const double* y, std::size_t n,
                   std::size_t n_before, const double* tq, double* yq, std::size_t nq,
                   double* scratch, std::size_t scratch_len,
                   const HermiteOptions& hermite) noexcept {
  if (check_knots(t, y, n) != Status::kOk || (nq > 0 && (tq == nullptr || yq == nullptr))) {
    return Status::kInvalidArgument;
  }
  if (method == InterpMethod::kLinear) {
    for (std::size_t q = 0; q < nq; ++q) {
      const std::size_t i = find_interval(t, n, tq[q]);
      const double slope = (y[i + 1] - y[i]) / (t[i + 1] - t[i]);
      yq[q] = slope * (tq[q] - t[i]) + y[i];
    }
    return Status::kOk;
  }
  if (method == InterpMethod::kHermite) {
    if (n_before == 0 || n_before >= n) {
      return Status::kInvalidArgument;
    }
    const std::size_t n_after = n - n_before;
    const std::size_t kb =
        hermite.fit_samples == 0 ? n_before : std::min(hermite.fit_samples, n_before);
    const std::size_t ka =
        hermite.fit_samples == 0 ? n_after : std::min(hermite.fit_samples, n_after);
    const std::size_t ia = n_before - 1;
    const double ht[2] = {t[ia], t[n_before]};
    const double hy[2] = {y[ia], y[n_before]};
    const double chord = (hy[1] - hy[0]) / (ht[1] - ht[0]);
    const double hd[2] = {
        lsq_slope_at(t + n_before - kb, y + n_before - kb, kb, ht[0], hermite.fit_degree, chord),
        lsq_slope_at(t + n_before, y + n_before, ka, ht[1], hermite.fit_degree, chord)};
    eval_hermite(ht, hy, hd, 2, tq, yq, nq);
    return Status::kOk;
  }
  if (scratch == nullptr || scratch_len < interpolate_scratch_size(n)) {
    return Status::kTooLarge;
  }
  double* d = scratch;
  Status st = Status::kOk;
  if (method == InterpMethod::kPchip) {
    st = pchip_slopes(t, y, n, d);
  } else if (method == InterpMethod::kSplineNotAKnot || method == InterpMethod::kSplineNatural) {
    st = spline_slopes(t, y, n, method == InterpMethod::kSplineNatural, d, scratch + n,
                       scratch_len - n);
  } else {
    return Status::kInvalidArgument;
  }
  if (st != Status::kOk) {
    return st;
  }
  eval_hermite(t, y, d, n, tq, yq, nq);
  return Status::kOk;
}

}  // namespace core::dsp
