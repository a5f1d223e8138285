#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/dsp/interpolate.hpp"
#include "golden.hpp"

using core::Status;
using core::dsp::InterpMethod;

namespace {

std::vector<double> run(InterpMethod m, const std::vector<double>& t, const std::vector<double>& y,
                        std::size_t n_before, const std::vector<double>& tq,
                        const core::dsp::HermiteOptions& h = {}) {
  std::vector<double> yq(tq.size());
  std::vector<double> scratch(core::dsp::interpolate_scratch_size(t.size()));
  REQUIRE(core::dsp::interpolate(m, t.data(), y.data(), t.size(), n_before, tq.data(), yq.data(),
                                 tq.size(), scratch.data(), scratch.size(), h) == Status::kOk);
  return yq;
}

}  // namespace

TEST_CASE("pchip and cubic splines equal SciPy's PchipInterpolator and CubicSpline",
          "[dsp][interp]") {
  std::size_t cases = 0;
  for (dsp_golden::Line& l : dsp_golden::read("interp.txt")) {
    const std::string name = l.str();
    const std::string method = l.str();
    const std::size_t n = l.count();
    const std::size_t nq = l.count();
    const std::vector<double> t = l.nums(n);
    const std::vector<double> y = l.nums(n);
    const std::vector<double> tq = l.nums(nq);
    const std::vector<double> want = l.nums(nq);
    const InterpMethod m = method == "pchip"               ? InterpMethod::kPchip
                           : method == "spline-not-a-knot" ? InterpMethod::kSplineNotAKnot
                                                           : InterpMethod::kSplineNatural;
    INFO(name << " " << method << " knots " << n);
    // Relative to the range of the knot values (queries may extrapolate beyond them).
    std::vector<double> range_of = y;
    const std::vector<double> got = run(m, t, y, n / 2, tq);
    double lo = y[0];
    double hi = y[0];
    for (double v : y) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    double worst = 0.0;
    for (std::size_t i = 0; i < nq; ++i) {
      worst = std::max(worst, std::abs(got[i] - want[i]) / (hi - lo));
    }
    CHECK(worst < 1e-10);
    ++cases;
  }
  CHECK(cases == 12 * 3);
}

TEST_CASE("interpolants reproduce the polynomials they are exact for", "[dsp][interp]") {
  std::vector<double> t;
  for (int i = 0; i < 6; ++i) {
    t.push_back(0.01 * i);
  }
  for (int i = 0; i < 6; ++i) {
    t.push_back(0.2 + 0.01 * i);
  }
  std::vector<double> tq;
  for (int i = 0; i <= 40; ++i) {
    tq.push_back(0.05 + 0.005 * i);
  }
  auto eval = [](const std::vector<double>& tt, auto f) {
    std::vector<double> v;
    for (double x : tt) {
      v.push_back(f(x));
    }
    return v;
  };
  auto line = [](double x) { return 3.0 - 40.0 * x; };
  auto quad = [](double x) { return 3.0 - 40.0 * x + 900.0 * x * x; };
  auto cubic = [](double x) { return 1.0 + x - 50.0 * x * x + 2000.0 * x * x * x; };
  const std::vector<double> yl = eval(t, line);
  const std::vector<double> yqd = eval(t, quad);
  const std::vector<double> yc = eval(t, cubic);
  for (const InterpMethod m :
       {InterpMethod::kLinear, InterpMethod::kPchip, InterpMethod::kSplineNotAKnot,
        InterpMethod::kSplineNatural, InterpMethod::kHermite}) {
    const std::vector<double> got = run(m, t, yl, 6, tq);
    for (std::size_t i = 0; i < tq.size(); ++i) {
      INFO(core::dsp::to_string(m) << " line at " << tq[i]);
      CHECK(got[i] == Approx(line(tq[i])).margin(1e-9));
    }
  }
  // Hermite with parabola-fitted end slopes is exact for a parabola; not-a-knot for a cubic.
  const std::vector<double> hq = run(InterpMethod::kHermite, t, yqd, 6, tq);
  const std::vector<double> sc = run(InterpMethod::kSplineNotAKnot, t, yc, 6, tq);
  for (std::size_t i = 0; i < tq.size(); ++i) {
    CHECK(hq[i] == Approx(quad(tq[i])).margin(1e-9));
    CHECK(sc[i] == Approx(cubic(tq[i])).margin(1e-9));
  }
  // A line fit (degree 1) is not exact for a parabola: the test can tell the options apart.
  core::dsp::HermiteOptions h1;
  h1.fit_degree = 1;
  const std::vector<double> hq1 = run(InterpMethod::kHermite, t, yqd, 6, tq, h1);
  double dev = 0.0;
  for (std::size_t i = 0; i < tq.size(); ++i) {
    dev = std::max(dev, std::abs(hq1[i] - quad(tq[i])));
  }
  CHECK(dev > 1e-3);
}

TEST_CASE("hermite: end velocities are least-squares slopes of the neighbourhood",
          "[dsp][interp]") {
  // A line with a noise spike on the last sample before the gap and a bend after it.
  std::vector<double> t = {0, 1, 2, 3, 4, 5, 26, 27, 28, 29, 30, 31};
  std::vector<double> y;
  for (double x : t) {
    y.push_back(2.0 * x + (x > 20.0 ? 0.3 * (x - 26.0) * (x - 26.0) : 0.0));
  }
  y[5] += 3.0;
  // Expected: line fit over the 4 knots nearest each side (t 2..5 and 26..29).
  auto lsq_slope = [&](std::size_t i0) {
    double st = 0.0, sy = 0.0, stt = 0.0, sty = 0.0;
    for (std::size_t i = i0; i < i0 + 4; ++i) {
      st += t[i];
      sy += y[i];
      stt += t[i] * t[i];
      sty += t[i] * y[i];
    }
    return (4.0 * sty - st * sy) / (4.0 * stt - st * st);
  };
  core::dsp::HermiteOptions opt;
  opt.fit_degree = 1;
  opt.fit_samples = 4;
  const double h = 1e-6;
  const std::vector<double> tq = {5.0, 5.0 + h, 26.0 - h, 26.0};
  const std::vector<double> v = run(InterpMethod::kHermite, t, y, 6, tq, opt);
  CHECK(v[0] == Approx(y[5]).margin(1e-12));
  CHECK(v[3] == Approx(y[6]).margin(1e-12));
  CHECK((v[1] - v[0]) / h == Approx(lsq_slope(2)).margin(1e-4));
  CHECK((v[3] - v[2]) / h == Approx(lsq_slope(6)).margin(1e-4));
  // The raw chord slope at the spike would be very different.
  CHECK(std::abs(lsq_slope(2) - (y[5] - y[4])) > 1.0);
}

TEST_CASE("interpolate rejects bad knots and small scratch", "[dsp][interp]") {
  const double t[4] = {0.0, 1.0, 1.0, 2.0};
  const double y[4] = {0.0, 1.0, 2.0, 3.0};
  const double tq[1] = {0.5};
  double yq[1];
  double scratch[20];
  CHECK(core::dsp::interpolate(InterpMethod::kPchip, t, y, 4, 2, tq, yq, 1, scratch, 20) ==
        Status::kInvalidArgument);
  const double t2[4] = {0.0, 1.0, 2.0, 3.0};
  CHECK(core::dsp::interpolate(InterpMethod::kPchip, t2, y, 1, 0, tq, yq, 1, scratch, 20) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::interpolate(InterpMethod::kSplineNatural, t2, y, 4, 2, tq, yq, 1, scratch, 19) ==
        Status::kTooLarge);
  CHECK(core::dsp::interpolate(InterpMethod::kHermite, t2, y, 4, 0, tq, yq, 1, scratch, 20) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::interpolate(InterpMethod::kHermite, t2, y, 4, 4, tq, yq, 1, scratch, 20) ==
        Status::kInvalidArgument);
  std::vector<double> many(core::dsp::kMaxKnots + 1);
  for (std::size_t i = 0; i < many.size(); ++i) {
    many[i] = static_cast<double>(i);
  }
  std::vector<double> big(5 * many.size());
  CHECK(core::dsp::interpolate(InterpMethod::kLinear, many.data(), many.data(), many.size(), 1, tq,
                               yq, 1, big.data(), big.size()) == Status::kInvalidArgument);
  // Linear and hermite need no scratch.
  CHECK(core::dsp::interpolate(InterpMethod::kLinear, t2, y, 4, 2, tq, yq, 1, nullptr, 0) ==
        Status::kOk);
  CHECK(yq[0] == Approx(0.5));
}
