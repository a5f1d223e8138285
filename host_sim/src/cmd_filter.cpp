// `gapless filter IN -o OUT (--lowpass HZ | --highpass HZ | --kalman M) [--order N] [--causal]
//  [--end MODE] [--noise Q] [--meas-noise MM]`: Butterworth filtering (or, with --kalman, the
// whole-segment RTS smoother of core/dsp/rts.hpp) of every marker, coordinate and visible segment
// on its own (never across a gap). Zero-phase by default with the fitted end padding of
// docs/FILTERS.md; --causal is the one-pass real-time behaviour (lags). The smoother is chosen
// by exactly one option of the "smoother" group; a new smoother (e.g. --kalman) adds one option
// to that group and one branch in run_filter().
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "core/dsp/rts.hpp"
#include "host_sim/commands.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/post/filter.hpp"

namespace host_sim {
namespace {

struct FilterArgs {
  std::string in;
  std::string out;
  // Smoother group (mutually exclusive; exactly one).
  double lowpass_hz = 0.0;
  double highpass_hz = 0.0;
  int kalman = 0;  // RTS smoother order (2, 3, 4); 0 = not chosen
  // Kalman options (docs/KALMAN.md): q in mm^2/s^(2m-1), 0 = the measured default; r in mm.
  double kalman_noise = 0.0;
  double kalman_meas_noise_mm = 1.0;
  // Butterworth options.
  int order = 4;
  bool causal = false;
  std::string end = "quadratic";
  bool quiet = false;
};

core::dsp::EndMode parse_end(const std::string& s) {
  for (const core::dsp::EndMode m : {core::dsp::EndMode::kOdd, core::dsp::EndMode::kOddFit,
                                     core::dsp::EndMode::kLinear, core::dsp::EndMode::kQuadratic}) {
    if (s == core::dsp::to_string(m)) {
      return m;
    }
  }
  throw Error("filter: --end must be odd, odd-fit, linear or quadratic (got '" + s + "')");
}

int run_filter(const FilterArgs& a) {
  Recording r = io::read_recording(a.in);
  std::string what;
  post::SegmentStats stats;
  if (a.lowpass_hz > 0.0 || a.highpass_hz > 0.0) {
    post::FilterOptions opt;
    opt.band = a.lowpass_hz > 0.0 ? core::dsp::BandType::kLowPass : core::dsp::BandType::kHighPass;
    opt.cutoff_hz = a.lowpass_hz > 0.0 ? a.lowpass_hz : a.highpass_hz;
    opt.order = a.order;
    opt.causal = a.causal;
    opt.end_mode = parse_end(a.end);
    stats = post::filter_recording(r, opt).stats;
    char buf[160];
    std::snprintf(buf, sizeof buf, "Butterworth %s order %d at %g Hz, %s",
                  a.lowpass_hz > 0.0 ? "low-pass" : "high-pass", a.order, opt.cutoff_hz,
                  a.causal ? "causal" : ("zero-phase, end " + a.end).c_str());
    what = buf;
  } else if (a.kalman != 0) {
    // Whole-segment RTS (core::dsp::rts_smooth_segment) per marker and visible segment.
    if (!(r.rate_hz > 0.0)) {
      throw Error("filter: --kalman needs the frame rate, and " + a.in + " has none");
    }
    core::dsp::KalmanParams kp = core::dsp::default_kalman_params(
        static_cast<core::dsp::KalmanOrder>(a.kalman), static_cast<float>(r.rate_hz));
    if (a.kalman_noise > 0.0) {
      kp.process_noise = static_cast<float>(a.kalman_noise);
    }
    kp.measurement_noise_mm = static_cast<float>(a.kalman_meas_noise_mm);
    std::vector<float> zbuf;
    std::vector<double> scratch;
    stats = post::for_each_segment_xyz(
        r,
        [&](const post::Segment& seg, const double* in, double* out) {
          zbuf.resize(3 * seg.count);
          for (std::size_t i = 0; i < zbuf.size(); ++i) {
            zbuf[i] = static_cast<float>(in[i]);
          }
          scratch.resize(core::dsp::rts_scratch_doubles(seg.count));
          if (core::dsp::rts_smooth_segment(
                  kp, zbuf.data(), nullptr, seg.count, zbuf.data(), nullptr, nullptr,
                  core::dsp::RtsScratch{scratch.data(), scratch.size()}) != core::Status::kOk) {
            throw Error("filter: --kalman: bad parameters (--noise " +
                        std::to_string(a.kalman_noise) + ", --meas-noise " +
                        std::to_string(a.kalman_meas_noise_mm) + ")");
          }
          for (std::size_t i = 0; i < zbuf.size(); ++i) {
            out[i] = static_cast<double>(zbuf[i]);
          }
        },
        2);
    char buf[160];
    std::snprintf(buf, sizeof buf, "Kalman RTS order %d, q %g, r %g mm", a.kalman,
                  static_cast<double>(kp.process_noise), a.kalman_meas_noise_mm);
    what = buf;
  } else {
    throw Error("filter: choose a smoother: --lowpass HZ, --highpass HZ or --kalman ORDER");
  }
  io::write_recording(r, a.out);
  if (!a.quiet) {
    std::printf("%s -> %s: %s; %zu segments (%zu samples) filtered, %zu short segments left\n",
                a.in.c_str(), a.out.c_str(), what.c_str(), stats.segments, stats.samples,
                stats.skipped);
  }
  return 0;
}

}  // namespace

void add_filter_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "filter",
      "Smooth every marker segment (Butterworth, zero-phase by default; never across gaps)");
  auto a = std::make_shared<FilterArgs>();
  cmd->add_option("IN", a->in, "Input recording (any format `gapless info` reads)")->required();
  cmd->add_option("-o,--output", a->out, "Output file (.c3d, .trc or .csv)")->required();
  auto* smoother = cmd->add_option_group("smoother", "Exactly one of");
  auto* lp = smoother->add_option("--lowpass", a->lowpass_hz, "Butterworth low-pass cut-off, Hz")
                 ->check(CLI::PositiveNumber);
  auto* hp = smoother->add_option("--highpass", a->highpass_hz, "Butterworth high-pass cut-off, Hz")
                 ->check(CLI::PositiveNumber);
  auto* kf = smoother->add_option("--kalman", a->kalman, "Kalman RTS smoother of order 2, 3 or 4")
                 ->check(CLI::IsMember({2, 3, 4}));
  lp->excludes(hp);
  kf->excludes(lp);
  kf->excludes(hp);
  smoother->require_option(1);
  cmd->add_option("--order", a->order, "Butterworth order (1..8)")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  cmd->add_flag("--causal", a->causal,
                "One causal pass (real-time behaviour) instead of zero-phase");
  cmd->add_option("--end", a->end,
                  "Zero-phase end padding: quadratic (default, least end deviation), linear, "
                  "odd-fit, odd (as SciPy sosfiltfilt)")
      ->check(CLI::IsMember({"odd", "odd-fit", "linear", "quadratic"}))
      ->capture_default_str();
  cmd->add_option("--noise", a->kalman_noise,
                  "Kalman process noise q, mm^2/s^(2m-1) (default: measured, docs/KALMAN.md)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--meas-noise", a->kalman_meas_noise_mm, "Kalman measurement noise, mm")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing on success");
  cmd->callback([&exit_code, a] { exit_code = run_filter(*a); });
}

}  // namespace host_sim
