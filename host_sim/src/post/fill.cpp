#include "host_sim/post/fill.hpp"

#include <string>
#include <vector>

#include "host_sim/error.hpp"

namespace host_sim::post {

FillReport fill_recording(Recording& r, const FillOptions& opt_in) {
  FillOptions opt = opt_in;
  if (opt.knots_per_side == 0) {
    opt.knots_per_side = opt.method == core::dsp::InterpMethod::kHermite ? 8 : 4;
  }
  if (opt.knots_per_side > core::dsp::kMaxKnots / 2) {
    throw Error("fill: knots per side must be 1.." + std::to_string(core::dsp::kMaxKnots / 2) +
                " (got " + std::to_string(opt.knots_per_side) + ")");
  }
  FillReport rep;
  const std::size_t frames = r.frame_count();
  std::vector<double> t;
  std::vector<double> y;
  std::vector<double> tq;
  std::vector<double> yq;
  std::vector<double> scratch;
  std::vector<std::size_t> knot_frames;
  core::dsp::HermiteOptions hopt;
  hopt.fit_samples = opt.knots_per_side;
  hopt.fit_degree = opt.hermite_fit_degree;
  for (std::size_t m = 0; m < r.marker_count(); ++m) {
    std::size_t f = 0;
    while (f < frames) {
      if (r.has(f, m)) {
        ++f;
        continue;
      }
      const std::size_t g0 = f;  // first missing frame
      while (f < frames && !r.has(f, m)) {
        ++f;
      }
      const std::size_t g1 = f;  // first present frame after the gap (or frames)
      if (g0 == 0 || g1 == frames) {
        ++rep.edge_gaps;
        continue;
      }
      const std::size_t len = g1 - g0;
      if (opt.max_gap_frames > 0 && len > opt.max_gap_frames) {
        ++rep.gaps_too_long;
        continue;
      }
      // Knots: up to k contiguous present samples on each side.
      knot_frames.clear();
      std::size_t before = 0;
      for (std::size_t b = g0; b-- > 0 && before < opt.knots_per_side && r.has(b, m);) {
        ++before;
      }
      for (std::size_t i = g0 - before; i < g0; ++i) {
        knot_frames.push_back(i);
      }
      for (std::size_t a = g1;
           a < frames && knot_frames.size() < before + opt.knots_per_side && r.has(a, m); ++a) {
        knot_frames.push_back(a);
      }
      const std::size_t n = knot_frames.size();
      t.resize(n);
      y.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        t[i] = static_cast<double>(knot_frames[i]);
      }
      tq.resize(len);
      yq.resize(3 * len);
      for (std::size_t i = 0; i < len; ++i) {
        tq[i] = static_cast<double>(g0 + i);
      }
      scratch.resize(core::dsp::interpolate_scratch_size(n));
      for (std::size_t c = 0; c < 3; ++c) {
        for (std::size_t i = 0; i < n; ++i) {
          y[i] = static_cast<double>(r.xyz_mm[3 * r.index(knot_frames[i], m) + c]);
        }
        const core::Status st =
            core::dsp::interpolate(opt.method, t.data(), y.data(), n, before, tq.data(),
                                   yq.data() + c * len, len, scratch.data(), scratch.size(), hopt);
        if (st != core::Status::kOk) {
          throw Error("fill: marker " + r.names.at(m) + " frames " + std::to_string(g0) + ".." +
                      std::to_string(g1 - 1) + ": interpolation failed (" + core::to_string(st) +
                      ")");
        }
      }
      for (std::size_t i = 0; i < len; ++i) {
        const Eigen::Vector3f p(static_cast<float>(yq[i]), static_cast<float>(yq[len + i]),
                                static_cast<float>(yq[2 * len + i]));
        r.set(g0 + i, m, p, SampleState::kFilled, 0.0F);
      }
      ++rep.gaps_filled;
      rep.samples_filled += len;
    }
  }
  return rep;
}

}  // namespace host_sim::post
