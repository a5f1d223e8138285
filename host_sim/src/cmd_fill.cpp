// `gapless fill IN -o OUT --method {linear,pchip,spline,spline-natural,hermite}
//  [--max-gap FRAMES] [--knots K]`: interpolates every interior gap (data on both sides) of
// every marker through the K visible samples on each side; filled samples are marked as filled.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <memory>
#include <string>

#include "host_sim/commands.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/post/fill.hpp"

namespace host_sim {
namespace {

struct FillArgs {
  std::string in;
  std::string out;
  std::string method = "spline";
  std::size_t max_gap = 0;
  std::size_t knots = 0;
  bool quiet = false;
};

core::dsp::InterpMethod parse_method(const std::string& s) {
  for (const core::dsp::InterpMethod m :
       {core::dsp::InterpMethod::kLinear, core::dsp::InterpMethod::kPchip,
        core::dsp::InterpMethod::kSplineNotAKnot, core::dsp::InterpMethod::kSplineNatural,
        core::dsp::InterpMethod::kHermite}) {
    if (s == core::dsp::to_string(m)) {
      return m;
    }
  }
  throw Error("fill: --method must be linear, pchip, spline, spline-natural or hermite (got '" + s +
              "')");
}

int run_fill(const FillArgs& a) {
  Recording r = io::read_recording(a.in);
  post::FillOptions opt;
  opt.method = parse_method(a.method);
  opt.max_gap_frames = a.max_gap;
  opt.knots_per_side = a.knots;
  const post::FillReport rep = post::fill_recording(r, opt);
  io::write_recording(r, a.out);
  if (!a.quiet) {
    std::printf(
        "%s -> %s: %s, %zu gaps filled (%zu samples); left missing: %zu longer than %s, %zu at "
        "the ends\n",
        a.in.c_str(), a.out.c_str(), a.method.c_str(), rep.gaps_filled, rep.samples_filled,
        rep.gaps_too_long, a.max_gap > 0 ? std::to_string(a.max_gap).c_str() : "no limit",
        rep.edge_gaps);
  }
  return 0;
}

}  // namespace

void add_fill_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("fill", "Interpolate interior gaps of every marker");
  auto a = std::make_shared<FillArgs>();
  cmd->add_option("IN", a->in, "Input recording (any format `gapless info` reads)")->required();
  cmd->add_option("-o,--output", a->out, "Output file (.c3d, .trc or .csv)")->required();
  cmd->add_option("--method", a->method,
                  "linear, pchip (SciPy PchipInterpolator), spline (CubicSpline not-a-knot), "
                  "spline-natural, hermite (end velocities from a local fit)")
      ->check(CLI::IsMember({"linear", "pchip", "spline", "spline-natural", "hermite"}))
      ->capture_default_str();
  cmd->add_option("--max-gap", a->max_gap, "Longest gap filled, frames (0 = no limit)")
      ->capture_default_str();
  cmd->add_option("--knots", a->knots,
                  "Visible samples used on each side of a gap (0 = 8 for hermite, 4 otherwise)")
      ->check(CLI::Range(0, 128))
      ->capture_default_str();
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing on success");
  cmd->callback([&exit_code, a] { exit_code = run_fill(*a); });
}

}  // namespace host_sim
