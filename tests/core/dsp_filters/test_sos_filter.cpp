#include <alloc_counter.hpp>
#include <catch2/catch.hpp>
#include <cmath>

#include "core/dsp/butterworth.hpp"
#include "core/dsp/interpolate.hpp"
#include "core/dsp/sos_filter.hpp"
#include "core/dsp/zero_phase.hpp"
#include "golden.hpp"

using core::Status;
using core::dsp::BandType;
using core::dsp::Sos;
using core::dsp::SosFilter;

namespace {
BandType band_of(const std::string& s) {
  return s == "lowpass" ? BandType::kLowPass : BandType::kHighPass;
}
}  // namespace

TEST_CASE("streaming sos filter equals scipy.signal.sosfilt (zero and steady zi)",
          "[dsp][sosfilt]") {
  std::size_t cases = 0;
  for (dsp_golden::Line& l : dsp_golden::read("sosfilt.txt")) {
    const std::string name = l.str();
    const int order = static_cast<int>(l.count());
    const BandType band = band_of(l.str());
    const double fc = l.num();
    const double rate = l.num();
    const bool zi = l.count() != 0;
    const std::vector<double> want = l.nums(l.count());
    const std::vector<double>& x = dsp_golden::signals().at(name).x;
    REQUIRE(x.size() == want.size());
    Sos sos;
    REQUIRE(core::dsp::design_butterworth(order, fc, rate, band, sos) == Status::kOk);
    SosFilter f;
    REQUIRE(f.configure(sos) == Status::kOk);
    if (zi) {
      f.reset_steady(x[0]);
    }
    std::vector<double> got(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      got[i] = f.step(x[i]);
    }
    INFO(name << " order " << order << " fc " << fc << " zi " << zi);
    // Double path: 1e-9 of the signal range (golden outputs are stored with 13 digits).
    CHECK(dsp_golden::max_rel_to_range(got, want, x) < 1e-9);
    ++cases;
  }
  CHECK(cases == 2 * 2 * 9 + 2);
}

TEST_CASE("steady-state start: a constant input gives a constant output from sample 0",
          "[dsp][sosfilt]") {
  for (int order = 1; order <= 8; ++order) {
    Sos sos;
    REQUIRE(core::dsp::design_butterworth(order, 4.0, 200.0, BandType::kLowPass, sos) ==
            Status::kOk);
    SosFilter f;
    REQUIRE(f.configure(sos) == Status::kOk);
    f.reset_steady(1234.5);
    double worst = 0.0;
    for (int i = 0; i < 500; ++i) {
      worst = std::max(worst, std::abs(f.step(1234.5) - 1234.5));
    }
    CHECK(worst < 1e-9);
    // Zero state rings in: the first output is far from the input.
    f.reset();
    CHECK(std::abs(f.step(1234.5) - 1234.5) > 1000.0);
  }
  SosFilter hp;
  Sos sos;
  REQUIRE(core::dsp::design_butterworth(4, 4.0, 200.0, BandType::kHighPass, sos) == Status::kOk);
  REQUIRE(hp.configure(sos) == Status::kOk);
  hp.reset_steady(-77.0);
  CHECK(std::abs(hp.step(-77.0)) < 1e-9);
  SosFilter empty;
  CHECK(empty.configure(Sos{}) == Status::kInvalidArgument);
  CHECK(empty.step(3.5) == 3.5);
}

TEST_CASE("filters, zero-phase and interpolation run without allocating", "[dsp][alloc]") {
  double x[400];
  for (int i = 0; i < 400; ++i) {
    x[i] = 100.0 * std::sin(0.05 * i) + 3.0 * std::sin(1.7 * i);
  }
  double y[400];
  double scratch[2000];
  double t[16];
  double ty[16];
  for (int i = 0; i < 16; ++i) {
    t[i] = i < 8 ? i : i + 20;
    ty[i] = x[static_cast<std::size_t>(t[i])];
  }
  double tq[20];
  double yq[20];
  for (int i = 0; i < 20; ++i) {
    tq[i] = 8 + i;
  }
  double sink = 0.0;
  alloc_counter::arm();
  Sos sos;
  REQUIRE(core::dsp::design_butterworth(4, 4.0, 200.0, BandType::kLowPass, sos) == Status::kOk);
  SosFilter f;
  REQUIRE(f.configure(sos) == Status::kOk);
  f.reset_steady(x[0]);
  for (int rep = 0; rep < 50; ++rep) {
    for (double v : x) {
      sink += f.step(v);
    }
  }
  f.process(x, y, 400);
  for (const core::dsp::EndMode m : {core::dsp::EndMode::kOdd, core::dsp::EndMode::kOddFit,
                                     core::dsp::EndMode::kLinear, core::dsp::EndMode::kQuadratic}) {
    core::dsp::ZeroPhaseOptions opt;
    opt.end = m;
    REQUIRE(core::dsp::zero_phase_filter(sos, x, y, 400, scratch, 2000, opt) == Status::kOk);
    sink += y[200];
  }
  for (const core::dsp::InterpMethod m :
       {core::dsp::InterpMethod::kLinear, core::dsp::InterpMethod::kPchip,
        core::dsp::InterpMethod::kSplineNotAKnot, core::dsp::InterpMethod::kSplineNatural,
        core::dsp::InterpMethod::kHermite}) {
    REQUIRE(core::dsp::interpolate(m, t, ty, 16, 8, tq, yq, 20, scratch, 2000) == Status::kOk);
    sink += yq[10];
  }
  const std::uint64_t allocs = alloc_counter::disarm();
  CHECK(allocs == 0);
  CHECK(std::isfinite(sink));
}
