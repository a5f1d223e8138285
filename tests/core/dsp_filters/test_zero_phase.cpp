#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/dsp/butterworth.hpp"
#include "core/dsp/zero_phase.hpp"
#include "golden.hpp"

using core::Status;
using core::dsp::BandType;
using core::dsp::EndMode;
using core::dsp::Sos;
using core::dsp::ZeroPhaseOptions;

namespace {

std::vector<double> filtfilt(const Sos& sos, const std::vector<double>& x,
                             const ZeroPhaseOptions& opt) {
  std::vector<double> y(x.size());
  // Exactly the scratch the call asks for, so an overrun would hit the vector's end.
  std::vector<double> scratch(core::dsp::zero_phase_scratch_size(sos, x.size(), opt));
  REQUIRE(core::dsp::zero_phase_filter(sos, x.data(), y.data(), x.size(), scratch.data(),
                                       scratch.size(), opt) == Status::kOk);
  return y;
}

Sos butter(int order, double fc, double rate, BandType band = BandType::kLowPass) {
  Sos sos;
  REQUIRE(core::dsp::design_butterworth(order, fc, rate, band, sos) == Status::kOk);
  return sos;
}

}  // namespace

TEST_CASE("zero-phase kOdd equals scipy.signal.sosfiltfilt(padtype='odd')", "[dsp][filtfilt]") {
  std::size_t cases = 0;
  for (dsp_golden::Line& l : dsp_golden::read("sosfiltfilt.txt")) {
    const std::string name = l.str();
    const int order = static_cast<int>(l.count());
    const std::string band = l.str();
    const double fc = l.num();
    const double rate = l.num();
    const std::size_t start = l.count();
    const std::size_t count = l.count();
    const std::size_t padlen = l.count();
    const std::vector<double> want = l.nums(count);
    const std::vector<double>& x = dsp_golden::signals().at(name).x;
    const std::vector<double> seg(x.begin() + static_cast<std::ptrdiff_t>(start),
                                  x.begin() + static_cast<std::ptrdiff_t>(start + count));
    const Sos sos =
        butter(order, fc, rate, band == "lowpass" ? BandType::kLowPass : BandType::kHighPass);
    CHECK(core::dsp::scipy_padlen(sos) == padlen);
    ZeroPhaseOptions opt;
    opt.end = EndMode::kOdd;
    CHECK(core::dsp::zero_phase_pad(sos, count, opt) == padlen);
    INFO(name << " order " << order << " " << band << " fc " << fc << " count " << count);
    CHECK(dsp_golden::max_rel_to_range(filtfilt(sos, seg, opt), want, seg) < 1e-9);
    ++cases;
  }
  CHECK(cases == 4 * 9 * 3);
}

TEST_CASE("zero-phase: short segments reduce the padding or pass through, never overrun",
          "[dsp][filtfilt]") {
  const Sos sos = butter(4, 4.0, 200.0);
  for (const EndMode m : {EndMode::kOdd, EndMode::kOddFit, EndMode::kLinear, EndMode::kQuadratic}) {
    ZeroPhaseOptions opt;
    opt.end = m;
    for (std::size_t n = 0; n <= 40; ++n) {
      std::vector<double> x(n);
      for (std::size_t i = 0; i < n; ++i) {
        x[i] = 10.0 + 0.5 * static_cast<double>(i) + std::sin(static_cast<double>(i));
      }
      const std::vector<double> y = filtfilt(sos, x, opt);
      for (std::size_t i = 0; i < n; ++i) {
        INFO(core::dsp::to_string(m) << " n " << n << " i " << i);
        REQUIRE(std::isfinite(y[i]));
        // Short, unsettled segments are not smoothed well, but stay near the data.
        CHECK(std::abs(y[i] - x[i]) < 0.5 * static_cast<double>(n) + 5.0);
      }
      if (n < 2) {
        CHECK(y == x);
      }
      if (m == EndMode::kOdd || m == EndMode::kOddFit) {
        CHECK(core::dsp::zero_phase_pad(sos, n, opt) <= (n == 0 ? 0 : n - 1));
      }
    }
    // min_samples: shorter segments are copied unchanged.
    opt.min_samples = 6;
    const std::vector<double> x5 = {1.0, 5.0, -3.0, 2.0, 8.0};
    CHECK(filtfilt(sos, x5, opt) == x5);
  }
  // Too little scratch is refused, not overrun.
  std::vector<double> x(100, 1.0);
  std::vector<double> y(100);
  std::vector<double> scratch(100);
  CHECK(core::dsp::zero_phase_filter(sos, x.data(), y.data(), 100, scratch.data(), 100) ==
        Status::kTooLarge);
  CHECK(core::dsp::zero_phase_filter(Sos{}, x.data(), y.data(), 100, scratch.data(), 100) ==
        Status::kInvalidArgument);
}

TEST_CASE("zero-phase: lines pass unchanged through the line-extrapolating end mode",
          "[dsp][filtfilt]") {
  const Sos sos = butter(4, 4.0, 200.0);
  std::vector<double> x(120);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = -300.0 + 2.5 * static_cast<double>(i);
  }
  ZeroPhaseOptions opt;
  opt.end = EndMode::kLinear;
  const std::vector<double> y = filtfilt(sos, x, opt);
  double worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    worst = std::max(worst, std::abs(y[i] - x[i]));
  }
  // The only error left is the start-up transient of a ramp, decayed over settle_samples (1e-3).
  CHECK(worst < 0.05);
}

// The study's end-of-data problem on the golden excerpts: cut a segment out of a longer signal,
// filter it alone and compare its last and first samples with the filtered long signal (which
// has no edge there). The fitted end modes must beat SciPy's odd reflection.
TEST_CASE("zero-phase: fitted end padding reduces the end-of-data deviation", "[dsp][filtfilt]") {
  double err_odd = 0.0;
  double err_lin = 0.0;
  std::size_t segs = 0;
  for (const char* name : {"sprint_rwr_z", "synth200"}) {
    const dsp_golden::Signal& s = dsp_golden::signals().at(name);
    const Sos sos = butter(4, s.rate_hz == 250.0 ? 10.0 : 6.0, s.rate_hz);
    ZeroPhaseOptions ref_opt;
    ref_opt.end = EndMode::kOdd;
    const std::vector<double> ref = filtfilt(sos, s.x, ref_opt);
    for (std::size_t start = 60; start + 100 <= s.x.size() - 60; start += 7) {
      const std::vector<double> seg(s.x.begin() + static_cast<std::ptrdiff_t>(start),
                                    s.x.begin() + static_cast<std::ptrdiff_t>(start + 100));
      ZeroPhaseOptions odd;
      odd.end = EndMode::kOdd;
      ZeroPhaseOptions lin;  // the default end mode with the cut-off's fit length
      lin.fit_samples = core::dsp::end_fit_samples(s.rate_hz == 250.0 ? 10.0 : 6.0, s.rate_hz);
      const std::vector<double> yo = filtfilt(sos, seg, odd);
      const std::vector<double> yl = filtfilt(sos, seg, lin);
      for (const std::size_t i : {std::size_t{0}, std::size_t{99}}) {
        err_odd += std::abs(yo[i] - ref[start + i]);
        err_lin += std::abs(yl[i] - ref[start + i]);
      }
      ++segs;
    }
  }
  INFO("mean end error odd " << err_odd / (2.0 * static_cast<double>(segs)) << " quadratic "
                             << err_lin / (2.0 * static_cast<double>(segs)));
  CHECK(segs > 10);
  CHECK(err_lin < 0.8 * err_odd);
}
