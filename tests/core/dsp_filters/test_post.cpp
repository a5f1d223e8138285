#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "core/dsp/sos_filter.hpp"
#include "core/dsp/zero_phase.hpp"
#include "host_sim/error.hpp"
#include "host_sim/post/fill.hpp"
#include "host_sim/post/filter.hpp"

using host_sim::Recording;
using host_sim::SampleState;

namespace {

// Two markers, 200 Hz; marker 0 a smooth curve with a noise line, gaps at 100..119 and
// 300..303 and a trailing gap from 390; marker 1 complete.
double truth(std::size_t f, std::size_t c) {
  const double t = static_cast<double>(f) / 200.0;
  return 100.0 * static_cast<double>(c + 1) * std::sin(2.0 * 3.14159265358979 * 0.7 * t + 0.3) +
         50.0;
}

Recording make() {
  Recording r;
  r.rate_hz = 200.0;
  r.resize(400, 2);
  r.names = {"A", "B"};
  for (std::size_t f = 0; f < 400; ++f) {
    for (std::size_t m = 0; m < 2; ++m) {
      const double noise = 2.0 * std::sin(1.9 * static_cast<double>(f) + static_cast<double>(m));
      const Eigen::Vector3f p(static_cast<float>(truth(f, 0) + noise),
                              static_cast<float>(truth(f, 1) + noise),
                              static_cast<float>(truth(f, 2) + noise));
      r.set(f, m, p, SampleState::kMeasured);
    }
  }
  for (std::size_t f = 100; f < 120; ++f) {
    r.set_missing(f, 0);
  }
  for (std::size_t f = 300; f < 304; ++f) {
    r.set_missing(f, 0);
  }
  for (std::size_t f = 390; f < 400; ++f) {
    r.set_missing(f, 0);
  }
  return r;
}

}  // namespace

TEST_CASE("segments: maximal runs of present samples", "[post]") {
  const Recording r = make();
  const auto s0 = host_sim::post::segments(r, 0);
  REQUIRE(s0.size() == 3);
  CHECK(s0[0].first == 0);
  CHECK(s0[0].count == 100);
  CHECK(s0[1].first == 120);
  CHECK(s0[1].count == 180);
  CHECK(s0[2].first == 304);
  CHECK(s0[2].count == 86);
  CHECK(host_sim::post::segments(r, 1).size() == 1);
}

TEST_CASE("filter_recording filters each segment alone, never across a gap", "[post]") {
  Recording r = make();
  const Recording before = r;
  host_sim::post::FilterOptions opt;
  opt.cutoff_hz = 5.0;
  const host_sim::post::FilterReport rep = host_sim::post::filter_recording(r, opt);
  CHECK(rep.stats.segments == 4);
  CHECK(rep.stats.samples == 100 + 180 + 86 + 400);
  CHECK(rep.sos.size() == 2);
  // States unchanged, gaps stay missing.
  CHECK(r.states == before.states);
  // Same result as filtering the middle segment of marker 0 by hand.
  core::dsp::ZeroPhaseOptions zo;
  zo.fit_samples = core::dsp::end_fit_samples(5.0, 200.0);
  for (std::size_t c = 0; c < 3; ++c) {
    std::vector<double> x(180);
    for (std::size_t i = 0; i < 180; ++i) {
      x[i] = static_cast<double>(before.pos(120 + i, 0)[static_cast<Eigen::Index>(c)]);
    }
    std::vector<double> y(180);
    std::vector<double> scratch(core::dsp::zero_phase_scratch_size(rep.sos, 180, zo));
    REQUIRE(core::dsp::zero_phase_filter(rep.sos, x.data(), y.data(), 180, scratch.data(),
                                         scratch.size(), zo) == core::Status::kOk);
    for (std::size_t i = 0; i < 180; ++i) {
      CHECK(static_cast<double>(r.pos(120 + i, 0)[static_cast<Eigen::Index>(c)]) ==
            Approx(y[i]).margin(1e-3));
    }
  }
  // The noise line (period ~3.3 frames) is removed: much closer to the truth than the input.
  double err_in = 0.0;
  double err_out = 0.0;
  for (std::size_t f = 150; f < 250; ++f) {
    err_in += std::abs(static_cast<double>(before.pos(f, 1).x()) - truth(f, 0));
    err_out += std::abs(static_cast<double>(r.pos(f, 1).x()) - truth(f, 0));
  }
  CHECK(err_out < 0.1 * err_in);
}

TEST_CASE("filter_recording: causal pass, short segments, bad parameters", "[post]") {
  Recording r = make();
  // A 3-sample island: shorter than order + 2, left as it is.
  for (std::size_t f = 200; f < 210; ++f) {
    if (f < 203 || f > 205) {
      r.set_missing(f, 1);
    }
  }
  const Recording before = r;
  host_sim::post::FilterOptions opt;
  opt.cutoff_hz = 5.0;
  opt.causal = true;
  const auto rep = host_sim::post::filter_recording(r, opt);
  CHECK(rep.stats.skipped == 1);
  for (std::size_t f = 203; f <= 205; ++f) {
    CHECK(r.pos(f, 1) == before.pos(f, 1));
  }
  // Causal: the first sample of a segment is unchanged (steady-state start), later ones lag.
  CHECK(r.pos(120, 0).x() == Approx(before.pos(120, 0).x()).margin(1e-3));
  core::dsp::SosFilter f;
  REQUIRE(f.configure(rep.sos) == core::Status::kOk);
  f.reset_steady(static_cast<double>(before.pos(0, 0).x()));
  double y = 0.0;
  for (std::size_t i = 0; i < 50; ++i) {
    y = f.step(static_cast<double>(before.pos(i, 0).x()));
  }
  CHECK(static_cast<double>(r.pos(49, 0).x()) == Approx(y).margin(1e-3));

  host_sim::post::FilterOptions bad;
  bad.cutoff_hz = 150.0;
  CHECK_THROWS_AS(host_sim::post::filter_recording(r, bad), host_sim::Error);
  bad.cutoff_hz = 5.0;
  bad.order = 9;
  CHECK_THROWS_AS(host_sim::post::filter_recording(r, bad), host_sim::Error);
  Recording norate = make();
  norate.rate_hz = 0.0;
  CHECK_THROWS_AS(host_sim::post::filter_recording(norate, opt), host_sim::Error);
}

TEST_CASE("fill_recording fills interior gaps up to max_gap and marks them filled", "[post]") {
  for (const core::dsp::InterpMethod m :
       {core::dsp::InterpMethod::kLinear, core::dsp::InterpMethod::kPchip,
        core::dsp::InterpMethod::kSplineNotAKnot, core::dsp::InterpMethod::kSplineNatural,
        core::dsp::InterpMethod::kHermite}) {
    Recording r = make();
    host_sim::post::FillOptions opt;
    opt.method = m;
    opt.max_gap_frames = 10;
    const host_sim::post::FillReport rep = host_sim::post::fill_recording(r, opt);
    INFO(core::dsp::to_string(m));
    CHECK(rep.gaps_filled == 1);
    CHECK(rep.samples_filled == 4);
    CHECK(rep.gaps_too_long == 1);
    CHECK(rep.edge_gaps == 1);
    for (std::size_t f = 300; f < 304; ++f) {
      CHECK(r.state(f, 0) == SampleState::kFilled);
      // A 4-frame gap in a slow curve: every method lands within the noise.
      CHECK(std::abs(static_cast<double>(r.pos(f, 0).y()) - truth(f, 1)) < 6.0);
    }
    CHECK(r.state(110, 0) == SampleState::kMissing);
    CHECK(r.state(395, 0) == SampleState::kMissing);
    CHECK(r.state(299, 0) == SampleState::kMeasured);

    // Without a limit the 20-frame gap is filled too.
    Recording all = make();
    opt.max_gap_frames = 0;
    const auto rep2 = host_sim::post::fill_recording(all, opt);
    CHECK(rep2.gaps_filled == 2);
    CHECK(rep2.samples_filled == 24);
    for (std::size_t f = 100; f < 120; ++f) {
      CHECK(all.state(f, 0) == SampleState::kFilled);
      // 20 frames with +-2 mm near-Nyquist noise on the knots: splines overshoot most.
      CHECK(std::abs(static_cast<double>(all.pos(f, 0).x()) - truth(f, 0)) < 25.0);
    }
  }
  Recording r = make();
  host_sim::post::FillOptions bad;
  bad.knots_per_side = core::dsp::kMaxKnots;
  CHECK_THROWS_AS(host_sim::post::fill_recording(r, bad), host_sim::Error);
}

TEST_CASE("fill_recording: linear fill is exact between the boundary samples", "[post]") {
  Recording r = make();
  host_sim::post::FillOptions opt;
  opt.method = core::dsp::InterpMethod::kLinear;
  opt.knots_per_side = 1;
  (void)host_sim::post::fill_recording(r, opt);
  const Eigen::Vector3f a = r.pos(299, 0);
  const Eigen::Vector3f b = r.pos(304, 0);
  for (std::size_t i = 0; i < 4; ++i) {
    const float w = static_cast<float>(i + 1) / 5.0F;
    const Eigen::Vector3f want = a + w * (b - a);
    CHECK((r.pos(300 + i, 0) - want).norm() < 1e-3F);
  }
}
