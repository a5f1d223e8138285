// dsp_filters_study [DATA_DIR]: measures, on real recordings, (1) the end-of-data deviation of
// zero-phase Butterworth filtering for each end mode and (2) the error of each gap
// interpolation method on artificial gaps cut into complete stretches. Prints the markdown
// tables of docs/FILTERS.md. Deterministic (fixed noise seed); takes a few seconds.
//
// (1) For every visible stretch long enough, the whole stretch is filtered (reference: no edge
// in its interior); then sub-segments of N samples, at least the filter's settle length away
// from the stretch's ends, are filtered on their own, and their first and last samples are
// compared with the reference at the same frames (position, mean over the last 10 samples,
// end velocity). Optionally white noise is added first (the same noisy data for reference and
// segments), standing in for raw 200 Hz data.
// (2) Gaps of L frames are cut at regular places into complete stretches, filled from the
// samples around them, and compared with the removed samples (3D distance, mm).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <random>
#include <string>
#include <vector>

#include "core/dsp/butterworth.hpp"
#include "core/dsp/interpolate.hpp"
#include "core/dsp/zero_phase.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/post/filter.hpp"

namespace {

const char* const kFiles[] = {
    "keenon+nimblephysics/data/osim/Sprinter/run0900cms.trc",
    "opensim-org+opensim-core/OpenSim/Sandbox/MatlabScripts/test_walking.trc",
    "keenon+nimblephysics/data/osim/AlanBug2/step_width.trc",
    "aclouthier+auto-marker-label/data/transfer_learning_data/KneeltoProne01.c3d",
    "keenon+nimblephysics/data/c3d/nick_freeform_001.c3d",
    "pyomeca+pyomeca/tests/data/markers.csv",
};

struct Loaded {
  std::string name;
  host_sim::Recording r;
};

struct Acc {
  std::vector<double> end;
  std::vector<double> last10;
  std::vector<double> vel;
  void add(const std::vector<double>& y, const double* ref, double rate) {
    const std::size_t n = y.size();
    end.push_back(std::abs(y[0] - ref[0]));
    end.push_back(std::abs(y[n - 1] - ref[n - 1]));
    double a = 0.0;
    double b = 0.0;
    for (std::size_t i = 0; i < 10; ++i) {
      a += std::abs(y[i] - ref[i]);
      b += std::abs(y[n - 1 - i] - ref[n - 1 - i]);
    }
    last10.push_back(a / 10.0);
    last10.push_back(b / 10.0);
    vel.push_back(std::abs((y[1] - y[0]) - (ref[1] - ref[0])) * rate);
    vel.push_back(std::abs((y[n - 1] - y[n - 2]) - (ref[n - 1] - ref[n - 2])) * rate);
  }
};

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) {
    s += x;
  }
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double pct(std::vector<double> v, double p) {
  if (v.empty()) {
    return 0.0;
  }
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1));
  return v[i];
}

struct Mode {
  const char* label;
  core::dsp::EndMode end;
  bool long_pad;
  double fit_periods;  // fit length in cut-off periods (0: SciPy)
};

std::vector<double> zp(const core::dsp::Sos& sos, const double* x, std::size_t n,
                       const core::dsp::ZeroPhaseOptions& opt) {
  std::vector<double> y(n);
  std::vector<double> scratch(core::dsp::zero_phase_scratch_size(sos, n, opt));
  if (core::dsp::zero_phase_filter(sos, x, y.data(), n, scratch.data(), scratch.size(), opt) !=
      core::Status::kOk) {
    std::fprintf(stderr, "zero_phase_filter failed\n");
    std::exit(1);
  }
  return y;
}

void end_study(const std::vector<Loaded>& files, double fc, std::size_t seglen, double noise_mm) {
  const Mode modes[] = {
      {"odd (SciPy sosfiltfilt, padlen 3*ntaps)", core::dsp::EndMode::kOdd, false, 0.0},
      {"odd, pad = settle length", core::dsp::EndMode::kOdd, true, 0.0},
      {"odd-fit (reflect about line fit, 0.12 T)", core::dsp::EndMode::kOddFit, true, 0.12},
      {"linear extrapolation (fit 0.12 T)", core::dsp::EndMode::kLinear, true, 0.12},
      {"quadratic extrapolation (fit 0.3 T) [default]", core::dsp::EndMode::kQuadratic, true, 0.3},
  };
  constexpr std::size_t kModes = sizeof(modes) / sizeof(modes[0]);
  Acc acc[kModes];
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::size_t stretches = 0;
  for (const Loaded& f : files) {
    const double rate = f.r.rate_hz;
    core::dsp::Sos sos;
    if (core::dsp::design_butterworth(4, fc, rate, core::dsp::BandType::kLowPass, sos) !=
        core::Status::kOk) {
      continue;
    }
    const std::size_t margin = core::dsp::settle_samples(sos);
    for (std::size_t m = 0; m < f.r.marker_count(); ++m) {
      for (const host_sim::post::Segment& s : host_sim::post::segments(f.r, m)) {
        if (s.count < seglen + 2 * margin) {
          continue;
        }
        for (Eigen::Index c = 0; c < 3; ++c) {
          std::vector<double> x(s.count);
          for (std::size_t i = 0; i < s.count; ++i) {
            x[i] = static_cast<double>(f.r.pos(s.first + i, m)[c]) + noise_mm * gauss(rng);
          }
          core::dsp::ZeroPhaseOptions ref_opt;
          ref_opt.end = core::dsp::EndMode::kOdd;
          const std::vector<double> ref = zp(sos, x.data(), x.size(), ref_opt);
          ++stretches;
          for (std::size_t s0 = margin; s0 + seglen + margin <= s.count; s0 += seglen / 2) {
            for (std::size_t k = 0; k < kModes; ++k) {
              core::dsp::ZeroPhaseOptions opt;
              opt.end = modes[k].end;
              opt.pad_samples = modes[k].long_pad ? core::dsp::settle_samples(sos) : 0;
              opt.fit_samples = std::max<std::size_t>(
                  modes[k].end == core::dsp::EndMode::kQuadratic ? 3 : 2,
                  static_cast<std::size_t>(std::lround(modes[k].fit_periods * rate / fc)));
              const std::vector<double> y = zp(sos, x.data() + s0, seglen, opt);
              acc[k].add(y, ref.data() + s0, rate);
            }
          }
        }
      }
    }
  }
  std::printf(
      "\n### End deviation: order-4 low-pass %g Hz, segments of %zu samples, added noise %g mm "
      "(%zu segment ends from %zu coordinate stretches)\n\n",
      fc, seglen, noise_mm, acc[0].end.size(), stretches);
  std::printf(
      "| end mode | end sample mean mm | p95 mm | max mm | last 10 mean mm | end velocity mean "
      "mm/s | p95 mm/s |\n|---|---|---|---|---|---|---|\n");
  for (std::size_t k = 0; k < kModes; ++k) {
    std::printf("| %s | %.3f | %.3f | %.2f | %.3f | %.1f | %.1f |\n", modes[k].label,
                mean(acc[k].end), pct(acc[k].end, 0.95), pct(acc[k].end, 1.0), mean(acc[k].last10),
                mean(acc[k].vel), pct(acc[k].vel, 0.95));
  }
}

struct FillMethod {
  const char* label;
  core::dsp::InterpMethod method;
  std::size_t k;
  int degree;
};

void gap_study(const std::vector<Loaded>& files) {
  const FillMethod methods[] = {
      {"linear", core::dsp::InterpMethod::kLinear, 1, 0},
      {"pchip, 4 knots/side", core::dsp::InterpMethod::kPchip, 4, 0},
      {"pchip, 10 knots/side", core::dsp::InterpMethod::kPchip, 10, 0},
      {"spline not-a-knot, 4/side", core::dsp::InterpMethod::kSplineNotAKnot, 4, 0},
      {"spline not-a-knot, 10/side", core::dsp::InterpMethod::kSplineNotAKnot, 10, 0},
      {"spline natural, 4/side", core::dsp::InterpMethod::kSplineNatural, 4, 0},
      {"hermite, line fit 4/side", core::dsp::InterpMethod::kHermite, 4, 1},
      {"hermite, parabola fit 8/side", core::dsp::InterpMethod::kHermite, 8, 2},
      {"hermite, parabola fit 16/side", core::dsp::InterpMethod::kHermite, 16, 2},
  };
  constexpr std::size_t kMethods = sizeof(methods) / sizeof(methods[0]);
  constexpr std::size_t kLens[] = {5, 10, 20, 30, 60};
  constexpr std::size_t kKmax = 16;
  std::printf(
      "\n### Gap filling: mean 3D error over the gap, mm (artificial gaps in complete "
      "stretches; gaps per length in the header)\n\n| method |");
  std::vector<std::vector<double>> err(kMethods, std::vector<double>(std::size(kLens), 0.0));
  std::vector<std::size_t> gaps(std::size(kLens), 0);
  std::vector<double> t;
  std::vector<double> y;
  std::vector<double> tq;
  std::vector<double> yq;
  std::vector<double> scratch(core::dsp::interpolate_scratch_size(2 * kKmax));
  for (std::size_t li = 0; li < std::size(kLens); ++li) {
    const std::size_t len = kLens[li];
    for (const Loaded& f : files) {
      for (std::size_t m = 0; m < f.r.marker_count(); ++m) {
        for (const host_sim::post::Segment& s : host_sim::post::segments(f.r, m)) {
          for (std::size_t g = kKmax; g + len + kKmax <= s.count; g += len + 2 * kKmax) {
            ++gaps[li];
            const std::size_t g0 = s.first + g;
            for (std::size_t k = 0; k < kMethods; ++k) {
              const std::size_t kk = methods[k].k;
              t.clear();
              for (std::size_t i = g0 - kk; i < g0; ++i) {
                t.push_back(static_cast<double>(i));
              }
              for (std::size_t i = g0 + len; i < g0 + len + kk; ++i) {
                t.push_back(static_cast<double>(i));
              }
              tq.resize(len);
              for (std::size_t i = 0; i < len; ++i) {
                tq[i] = static_cast<double>(g0 + i);
              }
              std::vector<double> e2(len, 0.0);
              core::dsp::HermiteOptions h;
              h.fit_samples = kk;
              h.fit_degree = methods[k].degree;
              for (Eigen::Index c = 0; c < 3; ++c) {
                y.resize(t.size());
                for (std::size_t i = 0; i < t.size(); ++i) {
                  y[i] = static_cast<double>(f.r.pos(static_cast<std::size_t>(t[i]), m)[c]);
                }
                yq.resize(len);
                if (core::dsp::interpolate(methods[k].method, t.data(), y.data(), t.size(), kk,
                                           tq.data(), yq.data(), len, scratch.data(),
                                           scratch.size(), h) != core::Status::kOk) {
                  std::fprintf(stderr, "interpolate failed\n");
                  std::exit(1);
                }
                for (std::size_t i = 0; i < len; ++i) {
                  const double d = yq[i] - static_cast<double>(f.r.pos(g0 + i, m)[c]);
                  e2[i] += d * d;
                }
              }
              double e = 0.0;
              for (double v : e2) {
                e += std::sqrt(v);
              }
              err[k][li] += e / static_cast<double>(len);
            }
          }
        }
      }
    }
  }
  for (std::size_t li = 0; li < std::size(kLens); ++li) {
    std::printf(" %zu frames (%zu) |", kLens[li], gaps[li]);
  }
  std::printf("\n|---|");
  for (std::size_t li = 0; li < std::size(kLens); ++li) {
    std::printf("---|");
  }
  std::printf("\n");
  for (std::size_t k = 0; k < kMethods; ++k) {
    std::printf("| %s |", methods[k].label);
    for (std::size_t li = 0; li < std::size(kLens); ++li) {
      std::printf(" %.2f |", gaps[li] > 0 ? err[k][li] / static_cast<double>(gaps[li]) : 0.0);
    }
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : GAPLESS_DATA_DIR;
  std::vector<Loaded> files;
  std::printf("Recordings (%s):\n\n", dir.c_str());
  for (const char* rel : kFiles) {
    try {
      Loaded l{rel, host_sim::io::read_recording(dir + "/" + rel)};
      std::printf("- `%s`: %g Hz, %zu markers, %zu frames\n", rel, l.r.rate_hz, l.r.marker_count(),
                  l.r.frame_count());
      files.push_back(std::move(l));
    } catch (const std::exception& e) {
      std::printf("- `%s`: skipped (%s)\n", rel, e.what());
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "dsp_filters_study: no recordings under %s\n", dir.c_str());
    return 77;
  }
  for (const double noise : {0.0, 1.0}) {
    for (const double fc : {4.0, 6.0}) {
      end_study(files, fc, 100, noise);
    }
  }
  end_study(files, 6.0, 50, 0.0);
  gap_study(files);
  return 0;
}
