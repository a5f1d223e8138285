// Butterworth design: a line-by-line port of scipy.signal's buttap -> lp2lp_zpk/lp2hp_zpk ->
// bilinear_zpk -> zpk2sos(pairing='nearest') so that coefficients and section order match SciPy.
#include "core/dsp/butterworth.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <numbers>

namespace core::dsp {
namespace {

using Cd = std::complex<double>;

// A small list of complex roots with erase, enough for order 8 plus the odd padding root.
struct Roots {
  std::array<Cd, 2 * kMaxButterworthOrder + 2> v{};
  std::size_t n = 0;
  void push(Cd c) noexcept { v[n++] = c; }
  void erase(std::size_t i) noexcept {
    for (std::size_t k = i + 1; k < n; ++k) {
      v[k - 1] = v[k];
    }
    --n;
  }
};

bool is_real(Cd c) noexcept {
  return c.imag() == 0.0;
}

// numpy.lexsort((abs(imag), real)): by real part, then by |imag|. Insertion sort, stable.
template <typename Less>
void stable_sort(Roots& r, Less less) noexcept {
  for (std::size_t i = 1; i < r.n; ++i) {
    const Cd x = r.v[i];
    std::size_t j = i;
    while (j > 0 && less(x, r.v[j - 1])) {
      r.v[j] = r.v[j - 1];
      --j;
    }
    r.v[j] = x;
  }
}

// scipy.signal._cplxreal, then concatenated as (complex halves with positive imag, reals).
void cplxreal(const Roots& in, Roots& out) noexcept {
  Roots z = in;
  stable_sort(z, [](Cd a, Cd b) {
    if (a.real() != b.real()) {
      return a.real() < b.real();
    }
    return std::abs(a.imag()) < std::abs(b.imag());
  });
  constexpr double kTol = 100.0 * 2.220446049250313e-16;
  Roots real;
  Roots pos;
  Roots neg;
  for (std::size_t i = 0; i < z.n; ++i) {
    const Cd c = z.v[i];
    if (std::abs(c.imag()) <= kTol * std::abs(c)) {
      real.push(Cd(c.real(), 0.0));
    } else if (c.imag() > 0.0) {
      pos.push(c);
    } else {
      neg.push(c);
    }
  }
  // Runs of equal real part are sorted by imaginary part in SciPy; a stable sort by
  // (real, imag) gives the same order.
  auto by_real_imag = [](Cd a, Cd b) {
    if (a.real() != b.real()) {
      return a.real() < b.real();
    }
    return a.imag() < b.imag();
  };
  stable_sort(pos, by_real_imag);
  stable_sort(neg, [](Cd a, Cd b) {
    if (a.real() != b.real()) {
      return a.real() < b.real();
    }
    return -a.imag() < -b.imag();
  });
  out.n = 0;
  for (std::size_t i = 0; i < pos.n && i < neg.n; ++i) {
    out.push((pos.v[i] + std::conj(neg.v[i])) / 2.0);
  }
  for (std::size_t i = 0; i < real.n; ++i) {
    out.push(real.v[i]);
  }
}

// digital: the "worst" root is the one closest to the unit circle (first on ties, as argmin).
std::size_t idx_worst(const Roots& p) noexcept {
  std::size_t best = 0;
  double best_d = std::abs(1.0 - std::abs(p.v[0]));
  for (std::size_t i = 1; i < p.n; ++i) {
    const double d = std::abs(1.0 - std::abs(p.v[i]));
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

enum class Which : std::uint8_t { kAny, kReal, kComplex };

// scipy's _nearest_real_complex_idx: argsort by distance (stable), first of the wanted kind.
// Returns z.n when none qualifies (cannot happen for Butterworth zeros).
std::size_t nearest_idx(const Roots& z, Cd to, Which which) noexcept {
  std::size_t best = z.n;
  double best_d = 0.0;
  for (std::size_t i = 0; i < z.n; ++i) {
    const bool real = is_real(z.v[i]);
    if ((which == Which::kReal && !real) || (which == Which::kComplex && real)) {
      continue;
    }
    const double d = std::abs(z.v[i] - to);
    if (best == z.n || d < best_d) {
      best = i;
      best_d = d;
    }
  }
  return best;
}

// numpy.poly of up to two roots, real part: [1, -(r1 + r2), r1 r2] placed right-aligned in b.
void poly2(const Cd* r, std::size_t n, double out[3]) noexcept {
  // numpy builds a = [1]; a = convolve(a, [1, -root]) per root.
  Cd a[3] = {Cd(1.0, 0.0), Cd(0.0, 0.0), Cd(0.0, 0.0)};
  std::size_t len = 1;
  for (std::size_t i = 0; i < n; ++i) {
    Cd next[3] = {Cd(0.0, 0.0), Cd(0.0, 0.0), Cd(0.0, 0.0)};
    for (std::size_t k = 0; k < len; ++k) {
      next[k] += a[k];
      next[k + 1] += -r[i] * a[k];
    }
    ++len;
    for (std::size_t k = 0; k < len; ++k) {
      a[k] = next[k];
    }
  }
  out[0] = 0.0;
  out[1] = 0.0;
  out[2] = 0.0;
  for (std::size_t k = 0; k < len; ++k) {
    out[3 - len + k] = a[k].real();
  }
}

Section single_zpksos(const Cd* z, std::size_t nz, const Cd* p, std::size_t np) noexcept {
  double b[3];
  double a[3];
  poly2(z, nz, b);
  poly2(p, np, a);
  Section s;
  s.b0 = b[0];
  s.b1 = b[1];
  s.b2 = b[2];
  // a is right-aligned too; for our sections a always has two roots (leading 1).
  s.a1 = a[1];
  s.a2 = a[2];
  if (np < 2) {
    // Not reached for Butterworth (poles are padded to pairs); keep a0 == 1 semantics.
    s.a1 = np == 1 ? a[2] : 0.0;
    s.a2 = 0.0;
  }
  return s;
}

Status zpk2sos(const Roots& z_in, const Roots& p_in, double k, Sos& out) noexcept {
  Roots z = z_in;
  Roots p = p_in;
  while (p.n < z.n) {
    p.push(Cd(0.0, 0.0));
  }
  while (z.n < p.n) {
    z.push(Cd(0.0, 0.0));
  }
  const std::size_t n_sections = (p.n + 1) / 2;
  if (n_sections > kMaxSections || n_sections == 0) {
    return Status::kInvalidArgument;
  }
  if (p.n % 2 == 1) {
    p.push(Cd(0.0, 0.0));
    z.push(Cd(0.0, 0.0));
  }
  Roots zc;
  Roots pc;
  cplxreal(z, zc);
  cplxreal(p, pc);
  z = zc;
  p = pc;

  std::array<Section, kMaxSections> sos{};
  for (std::size_t si = n_sections; si-- > 0;) {
    const std::size_t p1_idx = idx_worst(p);
    const Cd p1 = p.v[p1_idx];
    p.erase(p1_idx);
    std::size_t real_left = 0;
    for (std::size_t i = 0; i < p.n; ++i) {
      real_left += is_real(p.v[i]) ? 1U : 0U;
    }
    std::size_t real_z = 0;
    for (std::size_t i = 0; i < z.n; ++i) {
      real_z += is_real(z.v[i]) ? 1U : 0U;
    }
    if (is_real(p1) && real_left == 0) {
      // Special case (1): last remaining real pole.
      const std::size_t z1_idx = nearest_idx(z, p1, Which::kReal);
      if (z1_idx == z.n) {
        return Status::kInvalidArgument;
      }
      const Cd zz[2] = {z.v[z1_idx], Cd(0.0, 0.0)};
      z.erase(z1_idx);
      const Cd pp[2] = {p1, Cd(0.0, 0.0)};
      sos[si] = single_zpksos(zz, 2, pp, 2);
    } else if (p.n + 1 == z.n && !is_real(p1) && real_left == 1 && real_z == 1) {
      // Special case (2): one real pole and one real zero left; pair with a complex zero.
      const std::size_t z1_idx = nearest_idx(z, p1, Which::kComplex);
      if (z1_idx == z.n) {
        return Status::kInvalidArgument;
      }
      const Cd z1 = z.v[z1_idx];
      z.erase(z1_idx);
      const Cd zz[2] = {z1, std::conj(z1)};
      const Cd pp[2] = {p1, std::conj(p1)};
      sos[si] = single_zpksos(zz, 2, pp, 2);
    } else {
      Cd p2;
      if (is_real(p1)) {
        // The worst of the remaining real poles.
        std::size_t best = p.n;
        double best_d = 0.0;
        for (std::size_t i = 0; i < p.n; ++i) {
          if (!is_real(p.v[i])) {
            continue;
          }
          const double d = std::abs(1.0 - std::abs(p.v[i]));
          if (best == p.n || d < best_d) {
            best = i;
            best_d = d;
          }
        }
        if (best == p.n) {
          return Status::kInvalidArgument;
        }
        p2 = p.v[best];
        p.erase(best);
      } else {
        p2 = std::conj(p1);
      }
      const Cd pp[2] = {p1, p2};
      if (z.n > 0) {
        const std::size_t z1_idx = nearest_idx(z, p1, Which::kAny);
        const Cd z1 = z.v[z1_idx];
        z.erase(z1_idx);
        if (!is_real(z1)) {
          const Cd zz[2] = {z1, std::conj(z1)};
          sos[si] = single_zpksos(zz, 2, pp, 2);
        } else if (z.n > 0) {
          const std::size_t z2_idx = nearest_idx(z, p1, Which::kReal);
          if (z2_idx == z.n) {
            return Status::kInvalidArgument;
          }
          const Cd zz[2] = {z1, z.v[z2_idx]};
          z.erase(z2_idx);
          sos[si] = single_zpksos(zz, 2, pp, 2);
        } else {
          sos[si] = single_zpksos(&z1, 1, pp, 2);
        }
      } else {
        sos[si] = single_zpksos(nullptr, 0, pp, 2);
      }
    }
  }
  sos[0].b0 *= k;
  sos[0].b1 *= k;
  sos[0].b2 *= k;
  for (std::size_t i = 0; i < n_sections; ++i) {
    (void)out.push_back(sos[i]);
  }
  return Status::kOk;
}

}  // namespace

Status design_butterworth(int order, double cutoff_hz, double rate_hz, BandType band,
                          Sos& out) noexcept {
  out.clear();
  if (order < 1 || order > kMaxButterworthOrder || !std::isfinite(cutoff_hz) ||
      !std::isfinite(rate_hz) || rate_hz <= 0.0 || cutoff_hz <= 0.0 || cutoff_hz >= rate_hz / 2.0) {
    return Status::kInvalidArgument;
  }
  if (band != BandType::kLowPass && band != BandType::kHighPass) {
    return Status::kInvalidArgument;
  }
  const double wn = 2.0 * cutoff_hz / rate_hz;  // normalised to Nyquist
  constexpr double kFs = 2.0;                   // scipy's digital convention
  const double warped = 2.0 * kFs * std::tan(std::numbers::pi * wn / kFs);

  // buttap: p = -exp(1j*pi*m/(2N)), m = -N+1, -N+3, ..., N-1; no zeros; k = 1.
  Roots z;
  Roots p;
  for (int m = -order + 1; m < order; m += 2) {
    const double theta = std::numbers::pi * static_cast<double>(m) / (2.0 * order);
    p.push(-Cd(std::cos(theta), std::sin(theta)));
  }
  double k = 1.0;
  if (band == BandType::kLowPass) {
    for (std::size_t i = 0; i < p.n; ++i) {
      p.v[i] *= warped;
    }
    k *= std::pow(warped, static_cast<double>(order));
  } else {
    Cd prod_neg_p(1.0, 0.0);
    for (std::size_t i = 0; i < p.n; ++i) {
      prod_neg_p *= -p.v[i];
    }
    for (std::size_t i = 0; i < p.n; ++i) {
      p.v[i] = warped / p.v[i];
    }
    for (int i = 0; i < order; ++i) {
      z.push(Cd(0.0, 0.0));
    }
    k *= (Cd(1.0, 0.0) / prod_neg_p).real();
  }

  // bilinear_zpk with fs2 = 2 * fs.
  const double fs2 = 2.0 * kFs;
  const std::size_t degree = p.n - z.n;
  Cd num(1.0, 0.0);
  Cd den(1.0, 0.0);
  for (std::size_t i = 0; i < z.n; ++i) {
    num *= fs2 - z.v[i];
  }
  for (std::size_t i = 0; i < p.n; ++i) {
    den *= fs2 - p.v[i];
  }
  for (std::size_t i = 0; i < z.n; ++i) {
    z.v[i] = (fs2 + z.v[i]) / (fs2 - z.v[i]);
  }
  for (std::size_t i = 0; i < p.n; ++i) {
    p.v[i] = (fs2 + p.v[i]) / (fs2 - p.v[i]);
  }
  for (std::size_t i = 0; i < degree; ++i) {
    z.push(Cd(-1.0, 0.0));
  }
  k *= (num / den).real();

  const Status st = zpk2sos(z, p, k, out);
  if (st != Status::kOk) {
    out.clear();
  }
  return st;
}

double sos_gain(const Sos& sos, double f_hz, double rate_hz) noexcept {
  const double w = 2.0 * std::numbers::pi * f_hz / rate_hz;
  const Cd z1 = std::polar(1.0, -w);  // z^-1
  const Cd z2 = z1 * z1;
  Cd h(1.0, 0.0);
  for (const Section& s : sos) {
    h *= (s.b0 + s.b1 * z1 + s.b2 * z2) / (1.0 + s.a1 * z1 + s.a2 * z2);
  }
  return std::abs(h);
}

double max_pole_radius(const Sos& sos) noexcept {
  double r = 0.0;
  for (const Section& s : sos) {
    // Roots of z^2 + a1 z + a2.
    const double disc = s.a1 * s.a1 - 4.0 * s.a2;
    if (disc < 0.0) {
      r = std::max(r, std::sqrt(s.a2));
    } else {
      const double sq = std::sqrt(disc);
      r = std::max(r, std::max(std::abs((-s.a1 + sq) / 2.0), std::abs((-s.a1 - sq) / 2.0)));
    }
  }
  return r;
}

}  // namespace core::dsp
