// `gapless info` and `gapless convert` through the real binary (GAPLESS_BIN, set by CTest) on
// real recordings, read in place from ../shared/data.
#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "data_dir.hpp"
#include "host_sim/io/recording_io.hpp"

namespace fs = std::filesystem;
using test_support::data_path;

namespace {

struct Run {
  int code = -1;
  std::string out;
};

Run run(const std::string& args, bool with_stderr = true) {
  const char* bin = std::getenv("GAPLESS_BIN");
  REQUIRE(bin != nullptr);
  const std::string cmd = std::string(bin) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null");
  Run r;
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p) != nullptr) {
    r.out += buf.data();
  }
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string q(const std::string& s) {
  return "'" + s + "'";
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("gapless_cli_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string operator/(const char* name) const { return (path / name).string(); }
};

bool one_error_line(const Run& r) {
  return r.code != 0 && r.out.rfind("gapless: ", 0) == 0 && r.out.find('\n') == r.out.size() - 1;
}

}  // namespace

TEST_CASE("info and convert have --help") {
  const Run i = run("info --help");
  CHECK(i.code == 0);
  CHECK(i.out.find("--json") != std::string::npos);
  CHECK(i.out.find("--markers") != std::string::npos);
  const Run c = run("convert --help");
  CHECK(c.code == 0);
  CHECK(c.out.find("OUT") != std::string::npos);
}

TEST_CASE("info prints format, rate, frames, markers, missing and gaps of a real file") {
  const std::string f = data_path("pyomeca+pyomeca/tests/data/markers.csv");
  const Run r = run("info " + q(f) + " --markers");
  REQUIRE(r.code == 0);
  CHECK(r.out.find("format:     vicon-csv") != std::string::npos);
  CHECK(r.out.find("vendor:     Vicon Nexus") != std::string::npos);
  CHECK(r.out.find("rate:       100 Hz") != std::string::npos);
  CHECK(r.out.find("frames:     580 (first frame 1") != std::string::npos);
  CHECK(r.out.find("markers:    51 (0 never visible)") != std::string::npos);
  CHECK(r.out.find("missing:    1.03 %") != std::string::npos);
  CHECK(r.out.find("34 gaps, longest 71 frames") != std::string::npos);
  CHECK(r.out.find("boite:gauche_ext") != std::string::npos);  // the per-marker table
}

TEST_CASE("info --json is the documented schema") {
  const std::string f = data_path("Biomechanical-ToolKit+BTKData/Input/TRCSamples/Knee.trc");
  const Run r = run("info --json --markers " + q(f), false);
  REQUIRE(r.code == 0);
  const std::string& j = r.out;
  CHECK(j.rfind("{\n  \"schema\": \"gapless.info/1\",", 0) == 0);
  CHECK(j.find("\"format\": \"trc\"") != std::string::npos);
  CHECK(j.find("\"processor\": null") != std::string::npos);
  CHECK(j.find("\"rate_hz\": 200,") != std::string::npos);
  CHECK(j.find("\"frames\": 200,") != std::string::npos);
  CHECK(j.find("\"markers\": 71,") != std::string::npos);
  CHECK(j.find("\"never_visible\": 17,") != std::string::npos);
  CHECK(j.find("\"missing_percent\": 24.38,") != std::string::npos);
  CHECK(j.find("\"units_original\": \"mm\"") != std::string::npos);
  CHECK(j.find("\"warnings\": []") != std::string::npos);
  CHECK(j.find("{\"name\": \"genou1_ NewMarker\", \"missing_samples\": ") != std::string::npos);
  CHECK(j.find("\"never_visible\": true}") != std::string::npos);
  CHECK(j.back() == '\n');
  // Strings are escaped: a warning with quotes (unknown unit) stays valid JSON.
  const Run w = run("info --json " + q(data_path("mgb45+MoGapFill/gait-raw.c3d")), false);
  REQUIRE(w.code == 0);
  CHECK(w.out.find("\"format\": \"csv\"") != std::string::npos);
  CHECK(w.out.find("\"rate_hz\": 0,") != std::string::npos);
  CHECK(w.out.find("\"warnings\": [\"named .c3d") != std::string::npos);
}

TEST_CASE("convert refuses to overwrite its input, by path or by another name for it") {
  TempDir tmp;
  const std::string in = tmp / "in.trc";
  fs::copy_file(data_path("opensim-org+opensim-core/OpenSim/Common/Test/exampleFormat.trc"), in);
  const auto before = fs::file_size(in);
  Run r = run("convert " + q(in) + " " + q(in));
  CHECK(one_error_line(r));
  CHECK(r.out.find("refusing to overwrite") != std::string::npos);
  const std::string link = tmp / "link.trc";
  fs::create_hard_link(in, link);
  r = run("convert " + q(in) + " " + q(link));
  CHECK(one_error_line(r));
  r = run("convert " + q(in) + " " + q(tmp.path.string() + "/./in.trc"));
  CHECK(one_error_line(r));
  CHECK(fs::file_size(in) == before);
}

TEST_CASE("convert round trip C3D -> TRC -> CSV and C3D keeps the data") {
  TempDir tmp;
  const std::string src = data_path("opensim-org+opensim-core/OpenSim/Tests/shared/walking5.c3d");
  const std::string trc = tmp / "w.trc";
  const std::string csv = tmp / "w.csv";
  const std::string c3d = tmp / "w.c3d";
  REQUIRE(run("convert -q " + q(src) + " " + q(trc)).code == 0);
  REQUIRE(run("convert -q " + q(trc) + " " + q(csv)).code == 0);
  REQUIRE(run("convert -q " + q(csv) + " " + q(c3d)).code == 0);
  const host_sim::Recording a = host_sim::io::read_recording(src);
  const host_sim::Recording b = host_sim::io::read_recording(c3d);
  CHECK(b.format == "c3d");
  CHECK(b.names == a.names);
  CHECK(b.rate_hz == Approx(a.rate_hz).epsilon(1e-9));
  REQUIRE(b.frame_count() == a.frame_count());
  REQUIRE(b.marker_count() == a.marker_count());
  std::size_t bad = 0;
  for (std::size_t f = 0; f < a.frame_count(); ++f) {
    for (std::size_t m = 0; m < a.marker_count(); ++m) {
      if (a.has(f, m) != b.has(f, m) ||
          (a.has(f, m) && (a.pos(f, m) - b.pos(f, m)).cwiseAbs().maxCoeff() > 1e-3F)) {
        ++bad;
      }
    }
  }
  CHECK(bad == 0);
  const Run info = run("info " + q(trc));
  CHECK(info.out.find("missing:    45.52 %") != std::string::npos);
}

TEST_CASE("errors are one line starting with gapless:") {
  TempDir tmp;
  CHECK(one_error_line(run("info /nonexistent/x.trc")));
  CHECK(one_error_line(
      run("info " + q(data_path("Biomechanical-ToolKit+BTKData/Input/TRCSamples/Truncated.trc")))));
  CHECK(one_error_line(run(
      "info " + q(data_path("Biomechanical-ToolKit+BTKData/Input/C3DSamples/others/Empty.c3d")))));
  CHECK(one_error_line(run(
      "convert " + q(data_path("opensim-org+opensim-core/OpenSim/Common/Test/exampleFormat.trc")) +
      " " + q(tmp / "x.json"))));
  CHECK(one_error_line(run("info")));
  CHECK(one_error_line(run("convert onlyone.trc")));
}
