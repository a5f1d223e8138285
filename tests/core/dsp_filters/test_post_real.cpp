// host_sim::post and the `gapless filter` / `gapless fill` commands on real recordings.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <string>

#include "data_dir.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/post/fill.hpp"
#include "host_sim/post/filter.hpp"
#include "run_cli.hpp"

using host_sim::Recording;
using host_sim::SampleState;

namespace {
const char* const kGappy = "keenon+nimblephysics/data/c3d/nick_freeform_001.c3d";
const char* const kWalk = "opensim-org+opensim-core/OpenSim/Sandbox/MatlabScripts/test_walking.trc";
}  // namespace

TEST_CASE("fill_recording on a real recording with 510 gaps", "[post][real]") {
  const Recording before = host_sim::io::read_recording(test_support::data_path(kGappy));
  Recording r = before;
  host_sim::post::FillOptions opt;
  opt.max_gap_frames = 30;
  const host_sim::post::FillReport rep = host_sim::post::fill_recording(r, opt);
  // Count the interior gaps <= 30 frames independently.
  std::size_t want_gaps = 0;
  std::size_t want_samples = 0;
  for (std::size_t m = 0; m < before.marker_count(); ++m) {
    const auto segs = host_sim::post::segments(before, m);
    for (std::size_t i = 1; i < segs.size(); ++i) {
      const std::size_t len = segs[i].first - (segs[i - 1].first + segs[i - 1].count);
      if (len <= 30) {
        ++want_gaps;
        want_samples += len;
      }
    }
  }
  CHECK(want_gaps > 100);
  CHECK(rep.gaps_filled == want_gaps);
  CHECK(rep.samples_filled == want_samples);
  std::size_t filled = 0;
  for (std::size_t f = 0; f < r.frame_count(); ++f) {
    for (std::size_t m = 0; m < r.marker_count(); ++m) {
      if (before.has(f, m)) {
        REQUIRE(r.state(f, m) == before.state(f, m));
        REQUIRE(r.pos(f, m) == before.pos(f, m));
      } else if (r.state(f, m) == SampleState::kFilled) {
        ++filled;
        REQUIRE(r.pos(f, m).allFinite());
      }
    }
  }
  CHECK(filled == want_samples);
}

TEST_CASE("filter_recording on a real recording keeps gaps and smooths", "[post][real]") {
  const Recording before = host_sim::io::read_recording(test_support::data_path(kWalk));
  Recording r = before;
  host_sim::post::FilterOptions opt;
  opt.cutoff_hz = 6.0;
  const auto rep = host_sim::post::filter_recording(r, opt);
  CHECK(rep.stats.segments > 10);
  CHECK(r.states == before.states);
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t f = 0; f < r.frame_count(); ++f) {
    for (std::size_t m = 0; m < r.marker_count(); ++m) {
      if (before.has(f, m)) {
        sum += static_cast<double>((r.pos(f, m) - before.pos(f, m)).norm());
        ++n;
      }
    }
  }
  // A 6 Hz low-pass of walking moves samples by about a millimetre, not tens.
  const double mean_change = sum / static_cast<double>(n);
  CHECK(mean_change > 0.01);
  CHECK(mean_change < 5.0);
}

TEST_CASE("gapless filter and gapless fill commands", "[post][real][cli]") {
  const char* bin = std::getenv("GAPLESS_BIN");
  if (bin == nullptr) {
    WARN("GAPLESS_BIN not set; CLI not tested");
    return;
  }
  const std::string in = test_support::data_path(kGappy);
  const std::string filled = "test_dsp_post_real_filled.c3d";
  const std::string smooth = "test_dsp_post_real_smooth.trc";
  std::string cmd =
      std::string(bin) + " fill '" + in + "' -o " + filled + " --method hermite --max-gap 20 -q";
  REQUIRE(std::system(cmd.c_str()) == 0);
  cmd = std::string(bin) + " filter " + filled + " -o " + smooth + " --lowpass 6 --order 4 -q";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const Recording a = host_sim::io::read_recording(in);
  const Recording b = host_sim::io::read_recording(smooth);
  REQUIRE(b.frame_count() == a.frame_count());
  REQUIRE(b.marker_count() == a.marker_count());
  std::size_t more = 0;
  for (std::size_t f = 0; f < a.frame_count(); ++f) {
    for (std::size_t m = 0; m < a.marker_count(); ++m) {
      if (a.has(f, m)) {
        REQUIRE(b.has(f, m));
      } else if (b.has(f, m)) {
        ++more;
      }
    }
  }
  CHECK(more > 0);
  // Usage errors exit non-zero.
  cmd = std::string(bin) + " filter " + filled + " -o x.trc --lowpass 6 --highpass 2 2>/dev/null";
  CHECK(std::system(cmd.c_str()) != 0);
  cmd = std::string(bin) + " fill " + filled + " -o x.trc --method cubic 2>/dev/null";
  CHECK(std::system(cmd.c_str()) != 0);
}

TEST_CASE("gapless filter --kalman smooths per visible segment and keeps every gap",
          "[post][real][cli]") {
  const std::string in = test_support::data_path(kGappy);
  const std::string out = "test_dsp_post_real_kalman.c3d";
  const auto r = test_support::run_gapless("filter " + test_support::shell_quote(in) + " -o " +
                                           out + " --kalman 3");
  INFO(r.out);
  REQUIRE(r.code == 0);
  const Recording a = host_sim::io::read_recording(in);
  const Recording b = host_sim::io::read_recording(out);
  REQUIRE(b.frame_count() == a.frame_count());
  REQUIRE(b.marker_count() == a.marker_count());
  double max_change_mm = 0.0;
  std::size_t changed = 0;
  for (std::size_t f = 0; f < a.frame_count(); ++f) {
    for (std::size_t m = 0; m < a.marker_count(); ++m) {
      REQUIRE(a.has(f, m) == b.has(f, m));  // never across a gap, never into one
      if (a.has(f, m)) {
        const double d = (a.pos(f, m) - b.pos(f, m)).norm();
        max_change_mm = std::max(max_change_mm, d);
        changed += d > 1e-4 ? 1U : 0U;
      }
    }
  }
  CHECK(changed > 0);           // it did smooth
  CHECK(max_change_mm < 25.0);  // and stayed near the data
  CHECK(
      test_support::run_gapless("filter " + test_support::shell_quote(in) + " -o x.c3d --kalman 5")
          .code != 0);
}
