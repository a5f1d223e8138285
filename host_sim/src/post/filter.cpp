#include "host_sim/post/filter.hpp"

#include <cstdio>
#include <string>

#include "core/dsp/sos_filter.hpp"
#include "host_sim/error.hpp"

namespace host_sim::post {

std::vector<Segment> segments(const Recording& r, std::size_t marker) {
  std::vector<Segment> out;
  const std::size_t frames = r.frame_count();
  std::size_t f = 0;
  while (f < frames) {
    if (!r.has(f, marker)) {
      ++f;
      continue;
    }
    Segment s;
    s.marker = marker;
    s.first = f;
    while (f < frames && r.has(f, marker)) {
      ++f;
    }
    s.count = f - s.first;
    out.push_back(s);
  }
  return out;
}

SegmentStats for_each_segment_xyz(Recording& r, const SegmentXyzFn& fn, std::size_t min_samples) {
  SegmentStats st;
  std::vector<double> in;
  std::vector<double> out;
  for (std::size_t m = 0; m < r.marker_count(); ++m) {
    for (const Segment& s : segments(r, m)) {
      if (s.count < min_samples) {
        ++st.skipped;
        continue;
      }
      in.resize(3 * s.count);
      for (std::size_t i = 0; i < s.count; ++i) {
        const float* p = &r.xyz_mm[3 * r.index(s.first + i, m)];
        for (std::size_t c = 0; c < 3; ++c) {
          in[3 * i + c] = static_cast<double>(p[c]);
        }
      }
      out = in;
      fn(s, in.data(), out.data());
      for (std::size_t i = 0; i < s.count; ++i) {
        float* p = &r.xyz_mm[3 * r.index(s.first + i, m)];
        for (std::size_t c = 0; c < 3; ++c) {
          p[c] = static_cast<float>(out[3 * i + c]);
        }
      }
      ++st.segments;
      st.samples += s.count;
    }
  }
  return st;
}

SegmentStats for_each_segment(Recording& r, const CoordinateFn& fn, std::size_t min_samples) {
  std::vector<double> in;
  std::vector<double> out;
  return for_each_segment_xyz(
      r,
      [&](const Segment& s, const double* xyz_in, double* xyz_out) {
        in.resize(s.count);
        out.resize(s.count);
        for (int c = 0; c < 3; ++c) {
          const auto cc = static_cast<std::size_t>(c);
          for (std::size_t i = 0; i < s.count; ++i) {
            in[i] = xyz_in[3 * i + cc];
          }
          out = in;
          fn(s, c, in.data(), out.data());
          for (std::size_t i = 0; i < s.count; ++i) {
            xyz_out[3 * i + cc] = out[i];
          }
        }
      },
      min_samples);
}

FilterReport filter_recording(Recording& r, const FilterOptions& opt) {
  if (!(r.rate_hz > 0.0)) {
    throw Error("filter: the recording has no frame rate (rate_hz " + std::to_string(r.rate_hz) +
                ")");
  }
  FilterReport rep;
  if (core::dsp::design_butterworth(opt.order, opt.cutoff_hz, r.rate_hz, opt.band, rep.sos) !=
      core::Status::kOk) {
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "filter: cannot design order %d at %g Hz for a %g Hz recording (order 1..%d, "
                  "0 < cut-off < %g Hz)",
                  opt.order, opt.cutoff_hz, r.rate_hz, core::dsp::kMaxButterworthOrder,
                  r.rate_hz / 2.0);
    throw Error(msg);
  }
  const std::size_t min_samples =
      opt.min_samples > 0 ? opt.min_samples : static_cast<std::size_t>(opt.order) + 2;
  const core::dsp::Sos& sos = rep.sos;
  if (opt.causal) {
    core::dsp::SosFilter f;
    if (f.configure(sos) != core::Status::kOk) {
      throw Error("filter: empty filter cascade");
    }
    rep.stats = for_each_segment(
        r,
        [&f](const Segment& s, int, const double* in, double* out) {
          f.reset_steady(in[0]);  // each segment starts as if its first value had held forever
          f.process(in, out, s.count);
        },
        min_samples);
    return rep;
  }
  core::dsp::ZeroPhaseOptions zo;
  zo.end = opt.end_mode;
  zo.fit_samples = core::dsp::end_fit_samples(opt.cutoff_hz, r.rate_hz);
  zo.min_samples = min_samples;
  std::vector<double> scratch;
  rep.stats = for_each_segment(
      r,
      [&](const Segment& s, int, const double* in, double* out) {
        scratch.resize(core::dsp::zero_phase_scratch_size(sos, s.count, zo));
        const core::Status st =
            core::dsp::zero_phase_filter(sos, in, out, s.count, scratch.data(), scratch.size(), zo);
        if (st != core::Status::kOk) {
          throw Error(std::string("filter: zero-phase filter failed: ") + core::to_string(st));
        }
      },
      min_samples);
  return rep;
}

}  // namespace host_sim::post
