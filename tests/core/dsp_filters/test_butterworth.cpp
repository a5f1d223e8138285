#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "core/dsp/butterworth.hpp"
#include "golden.hpp"

using core::Status;
using core::dsp::BandType;
using core::dsp::Sos;

TEST_CASE("butterworth sos equals scipy.signal.butter(..., output='sos') on the grid",
          "[dsp][butterworth]") {
  std::size_t cases = 0;
  double worst = 0.0;
  for (dsp_golden::Line& l : dsp_golden::read("butter_sos.txt")) {
    const int order = static_cast<int>(l.count());
    const std::string band = l.str();
    const double fc = l.num();
    const double rate = l.num();
    const std::size_t ns = l.count();
    const std::vector<double> want = l.nums(6 * ns);
    Sos sos;
    REQUIRE(core::dsp::design_butterworth(
                order, fc, rate, band == "lowpass" ? BandType::kLowPass : BandType::kHighPass,
                sos) == Status::kOk);
    INFO(order << " " << band << " " << fc << " Hz @ " << rate << " Hz");
    REQUIRE(sos.size() == ns);
    for (std::size_t s = 0; s < ns; ++s) {
      const double got[6] = {sos[s].b0, sos[s].b1, sos[s].b2, 1.0, sos[s].a1, sos[s].a2};
      double row = 0.0;
      for (int c = 0; c < 6; ++c) {
        row = std::max(row, std::abs(want[6 * s + static_cast<std::size_t>(c)]));
      }
      for (int c = 0; c < 6; ++c) {
        const double w = want[6 * s + static_cast<std::size_t>(c)];
        INFO("section " << s << " coefficient " << c << " got " << got[c] << " want " << w);
        // 1e-10 relative to the coefficient (plus 1e-15 of the row for coefficients near 0).
        const double err = std::abs(got[c] - w);
        CHECK(err <= 1e-10 * std::abs(w) + 1e-15 * row);
        if (std::abs(w) > 0.0) {
          worst = std::max(worst, err / std::abs(w));
        }
      }
      // First-order sections must be exactly first order (sosfiltfilt's padlen counts them).
      CHECK((sos[s].b2 == 0.0) == (want[6 * s + 2] == 0.0));
      CHECK((sos[s].a2 == 0.0) == (want[6 * s + 5] == 0.0));
    }
    ++cases;
  }
  CHECK(cases == 8 * 2 * 8);
  WARN("worst relative coefficient error vs SciPy: " << worst);
}

TEST_CASE("butterworth response: -3 dB at the cut-off, unit pass-band", "[dsp][butterworth]") {
  for (int order = 1; order <= 8; ++order) {
    for (const double fc : {0.5, 4.0, 6.0, 10.0, 49.0}) {
      Sos lp;
      Sos hp;
      REQUIRE(core::dsp::design_butterworth(order, fc, 100.0, BandType::kLowPass, lp) ==
              Status::kOk);
      REQUIRE(core::dsp::design_butterworth(order, fc, 100.0, BandType::kHighPass, hp) ==
              Status::kOk);
      CHECK(lp.size() == static_cast<std::size_t>((order + 1) / 2));
      CHECK(core::dsp::sos_gain(lp, fc, 100.0) == Approx(std::sqrt(0.5)).epsilon(1e-9));
      CHECK(core::dsp::sos_gain(hp, fc, 100.0) == Approx(std::sqrt(0.5)).epsilon(1e-9));
      CHECK(core::dsp::sos_gain(lp, 0.0, 100.0) == Approx(1.0).epsilon(1e-9));
      CHECK(core::dsp::sos_gain(hp, 50.0, 100.0) == Approx(1.0).epsilon(1e-9));
      CHECK(core::dsp::max_pole_radius(lp) < 1.0);
      CHECK(core::dsp::max_pole_radius(hp) < 1.0);
    }
  }
}

TEST_CASE("butterworth rejects bad parameters", "[dsp][butterworth]") {
  Sos sos;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(core::dsp::design_butterworth(0, 4.0, 200.0, BandType::kLowPass, sos) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::design_butterworth(9, 4.0, 200.0, BandType::kLowPass, sos) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::design_butterworth(4, 0.0, 200.0, BandType::kLowPass, sos) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::design_butterworth(4, -1.0, 200.0, BandType::kLowPass, sos) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::design_butterworth(4, 100.0, 200.0, BandType::kHighPass, sos) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::design_butterworth(4, 4.0, 0.0, BandType::kLowPass, sos) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::design_butterworth(4, nan, 200.0, BandType::kLowPass, sos) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::design_butterworth(4, 4.0, nan, BandType::kLowPass, sos) ==
        Status::kInvalidArgument);
  CHECK(core::dsp::design_butterworth(4, 4.0, 200.0, static_cast<BandType>(7), sos) ==
        Status::kInvalidArgument);
  CHECK(sos.empty());
  // Just inside the limits works.
  CHECK(core::dsp::design_butterworth(8, 99.9, 200.0, BandType::kLowPass, sos) == Status::kOk);
  CHECK(core::dsp::design_butterworth(1, 1e-3, 200.0, BandType::kHighPass, sos) == Status::kOk);
}
