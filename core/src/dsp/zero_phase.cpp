#include "core/dsp/zero_phase.hpp"

#include <algorithm>
#include <cmath>

#include "core/dsp/sos_filter.hpp"

namespace core::dsp {
namespace {

// Least-squares polynomial (degree 0..2) through samples v[0..k) at abscissae t = 0, 1, ..., k-1
// measured from the end sample outwards (v[0] is the end sample). Returns c with
// p(t) = c0 + c1 t + c2 t^2, where t < 0 is beyond the end.
struct Poly2 {
  double c0 = 0.0;
  double c1 = 0.0;
  double c2 = 0.0;
  [[nodiscard]] double at(double t) const noexcept { return c0 + t * (c1 + t * c2); }
};

// Samples are taken at abscissa t_j = j for j = 0..k-1 going inwards; the caller evaluates the
// continuation at t = -1, -2, ... (outwards).
template <typename Get>
Poly2 fit_end(Get get, std::size_t k, int degree) noexcept {
  Poly2 p;
  if (k == 0) {
    return p;
  }
  if (k < 2) {
    degree = 0;
  } else if (k < 3 && degree > 1) {
    degree = 1;
  }
  // Normal equations in the centred variable u = t - tm for conditioning.
  const double tm = static_cast<double>(k - 1) / 2.0;
  double s[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
  double r[3] = {0.0, 0.0, 0.0};
  for (std::size_t j = 0; j < k; ++j) {
    const double u = static_cast<double>(j) - tm;
    const double v = get(j);
    double up = 1.0;
    for (int e = 0; e < 5; ++e) {
      s[e] += up;
      if (e < 3) {
        r[e] += up * v;
      }
      up *= u;
    }
  }
  double a0 = 0.0;
  double a1 = 0.0;
  double a2 = 0.0;
  if (degree == 0) {
    a0 = r[0] / s[0];
  } else if (degree == 1) {
    // Centred: s[1] == 0 up to rounding.
    a1 = r[1] / s[2];
    a0 = (r[0] - a1 * s[1]) / s[0];
  } else {
    // 3x3 symmetric system [s0 s1 s2; s1 s2 s3; s2 s3 s4] a = r by Cramer's rule.
    const double m00 = s[0], m01 = s[1], m02 = s[2], m11 = s[2], m12 = s[3], m22 = s[4];
    const double det = m00 * (m11 * m22 - m12 * m12) - m01 * (m01 * m22 - m12 * m02) +
                       m02 * (m01 * m12 - m11 * m02);
    if (det == 0.0) {
      return fit_end(get, k, 1);
    }
    a0 = (r[0] * (m11 * m22 - m12 * m12) - m01 * (r[1] * m22 - m12 * r[2]) +
          m02 * (r[1] * m12 - m11 * r[2])) /
         det;
    a1 = (m00 * (r[1] * m22 - m12 * r[2]) - r[0] * (m01 * m22 - m12 * m02) +
          m02 * (m01 * r[2] - r[1] * m02)) /
         det;
    a2 = (m00 * (m11 * r[2] - r[1] * m12) - m01 * (m01 * r[2] - r[1] * m02) +
          r[0] * (m01 * m12 - m11 * m02)) /
         det;
  }
  // Back to t: a0 + a1 (t - tm) + a2 (t - tm)^2.
  p.c0 = a0 - a1 * tm + a2 * tm * tm;
  p.c1 = a1 - 2.0 * a2 * tm;
  p.c2 = a2;
  return p;
}

std::size_t first_order_sections(const Sos& sos) noexcept {
  std::size_t zb = 0;
  std::size_t za = 0;
  for (const Section& s : sos) {
    zb += s.b2 == 0.0 ? 1U : 0U;
    za += s.a2 == 0.0 ? 1U : 0U;
  }
  return std::min(zb, za);
}

}  // namespace

const char* to_string(EndMode m) noexcept {
  switch (m) {
    case EndMode::kOdd:
      return "odd";
    case EndMode::kOddFit:
      return "odd-fit";
    case EndMode::kLinear:
      return "linear";
    case EndMode::kQuadratic:
      return "quadratic";
  }
  return "?";
}

std::size_t end_fit_samples(double cutoff_hz, double rate_hz) noexcept {
  if (!(cutoff_hz > 0.0) || !(rate_hz > 0.0) || !std::isfinite(rate_hz / cutoff_hz)) {
    return 0;
  }
  const double k = std::round(0.3 * rate_hz / cutoff_hz);
  return std::max<std::size_t>(3, static_cast<std::size_t>(std::min(k, 1e6)));
}

std::size_t scipy_padlen(const Sos& sos) noexcept {
  return 3 * (2 * sos.size() + 1 - first_order_sections(sos));
}

std::size_t settle_samples(const Sos& sos) noexcept {
  const double r = max_pole_radius(sos);
  if (!(r > 0.0) || r >= 1.0) {
    return scipy_padlen(sos);
  }
  const double n = std::ceil(std::log(1e-3) / std::log(r));
  return std::max(scipy_padlen(sos), static_cast<std::size_t>(std::min(n, 1e6)));
}

std::size_t zero_phase_pad(const Sos& sos, std::size_t n, const ZeroPhaseOptions& opt) noexcept {
  if (n < std::max<std::size_t>(2, opt.min_samples)) {
    return 0;
  }
  std::size_t pad = opt.pad_samples;
  if (pad == 0) {
    pad = opt.end == EndMode::kOdd ? scipy_padlen(sos) : settle_samples(sos);
  }
  if (opt.end == EndMode::kOdd || opt.end == EndMode::kOddFit) {
    // A reflection needs pad real samples beside the end one (SciPy requires n > padlen).
    pad = std::min(pad, n - 1);
  }
  return pad;
}

std::size_t zero_phase_scratch_size(const Sos& sos, std::size_t n,
                                    const ZeroPhaseOptions& opt) noexcept {
  return n + 2 * zero_phase_pad(sos, n, opt);
}

Status zero_phase_filter(const Sos& sos, const double* x, double* y, std::size_t n, double* scratch,
                         std::size_t scratch_len, const ZeroPhaseOptions& opt) noexcept {
  if (sos.empty() || (n > 0 && (x == nullptr || y == nullptr))) {
    return Status::kInvalidArgument;
  }
  if (n < std::max<std::size_t>(2, opt.min_samples)) {
    for (std::size_t i = 0; i < n; ++i) {
      y[i] = x[i];
    }
    return Status::kOk;
  }
  const std::size_t pad = zero_phase_pad(sos, n, opt);
  const std::size_t len = n + 2 * pad;
  if (scratch == nullptr || scratch_len < len) {
    return Status::kTooLarge;
  }
  double* ext = scratch;
  for (std::size_t i = 0; i < n; ++i) {
    ext[pad + i] = x[i];
  }
  const std::size_t fit = std::min(n, opt.fit_samples == 0 ? kDefaultFitSamples : opt.fit_samples);
  switch (opt.end) {
    case EndMode::kOdd: {
      for (std::size_t i = 1; i <= pad; ++i) {
        ext[pad - i] = 2.0 * x[0] - x[i];
        ext[pad + n - 1 + i] = 2.0 * x[n - 1] - x[n - 1 - i];
      }
      break;
    }
    case EndMode::kOddFit: {
      const Poly2 left = fit_end([x](std::size_t j) { return x[j]; }, fit, 1);
      const Poly2 right = fit_end([x, n](std::size_t j) { return x[n - 1 - j]; }, fit, 1);
      for (std::size_t i = 1; i <= pad; ++i) {
        ext[pad - i] = 2.0 * left.c0 - x[i];
        ext[pad + n - 1 + i] = 2.0 * right.c0 - x[n - 1 - i];
      }
      break;
    }
    case EndMode::kLinear:
    case EndMode::kQuadratic: {
      const int degree = opt.end == EndMode::kLinear ? 1 : 2;
      const Poly2 left = fit_end([x](std::size_t j) { return x[j]; }, fit, degree);
      const Poly2 right = fit_end([x, n](std::size_t j) { return x[n - 1 - j]; }, fit, degree);
      for (std::size_t i = 1; i <= pad; ++i) {
        const double t = -static_cast<double>(i);
        ext[pad - i] = left.at(t);
        ext[pad + n - 1 + i] = right.at(t);
      }
      break;
    }
  }

  SosFilter f;
  if (f.configure(sos) != Status::kOk) {
    return Status::kInvalidArgument;
  }
  f.reset_steady(ext[0]);
  f.process(ext, ext, len);
  f.reset_steady(ext[len - 1]);
  for (std::size_t i = len; i-- > 0;) {
    ext[i] = f.step(ext[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    y[i] = ext[pad + i];
  }
  return Status::kOk;
}

}  // namespace core::dsp
