// Text formats and dispatch on the real recordings in ../shared/data (read in place, never
// copied). Expected counts come from the data set's own SOURCES.md table, parsed here.
#include <unistd.h>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "data_dir.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/c3d.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/io/text_formats.hpp"
#include "host_sim/io/trc.hpp"

using host_sim::Error;
using host_sim::Recording;
using host_sim::SampleState;
using test_support::data_path;
namespace io = host_sim::io;
namespace fs = std::filesystem;

namespace {

std::string lower(std::string s) {
  for (char& c : s) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return s;
}

// Gap count and longest gap over the markers that are seen at least once (the convention of
// SOURCES.md, which does not count never-visible markers as gaps).
struct Visible {
  double missing_percent = 0.0;
  std::size_t gaps = 0;
  std::size_t longest = 0;
};
Visible visible_stats(const Recording& r) {
  Visible v;
  const host_sim::GapStats all = host_sim::gap_stats(r);
  v.missing_percent = all.samples == 0 ? 0.0
                                       : 100.0 * static_cast<double>(all.missing) /
                                             static_cast<double>(all.samples);
  for (std::size_t m = 0; m < r.marker_count(); ++m) {
    const host_sim::GapStats g = host_sim::gap_stats(r, m);
    if (!g.never_visible) {
      v.gaps += g.gaps;
      v.longest = std::max(v.longest, g.longest_gap);
    }
  }
  return v;
}

struct SourceRow {
  std::string file;
  std::string hz;
  std::string markers;
  std::string frames;
  std::string gaps;  // "1.03% / 34 / 71"
};

std::vector<SourceRow> source_rows() {
  std::ifstream in(data_path("SOURCES.md"));
  std::vector<SourceRow> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("| `", 0) != 0) {
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string cell;
    while (std::getline(ss, cell, '|')) {
      const auto b = cell.find_first_not_of(' ');
      const auto e = cell.find_last_not_of(' ');
      cells.push_back(b == std::string::npos ? std::string() : cell.substr(b, e - b + 1));
    }
    if (cells.size() < 6) {
      continue;
    }
    SourceRow r;
    r.file = cells[0].substr(1, cells[0].size() - 2);
    r.hz = cells[2];
    r.markers = cells[3];
    r.frames = cells[4];
    r.gaps = cells[5];
    rows.push_back(r);
  }
  return rows;
}

void require_same_samples(const Recording& a, const Recording& b, float tol_mm,
                          bool same_filled_state) {
  REQUIRE(a.frame_count() == b.frame_count());
  REQUIRE(a.marker_count() == b.marker_count());
  std::size_t bad = 0;
  for (std::size_t f = 0; f < a.frame_count(); ++f) {
    for (std::size_t m = 0; m < a.marker_count(); ++m) {
      if (a.has(f, m) != b.has(f, m)) {
        ++bad;
        continue;
      }
      if (!a.has(f, m)) {
        continue;
      }
      if ((a.pos(f, m) - b.pos(f, m)).cwiseAbs().maxCoeff() > tol_mm) {
        ++bad;
      }
      if (same_filled_state && a.state(f, m) != b.state(f, m)) {
        ++bad;
      }
    }
  }
  CHECK(bad == 0);
}

// Index of marker `name` in r, also trying without a "subject:" prefix.
std::ptrdiff_t find_marker(const Recording& r, const std::string& name) {
  std::ptrdiff_t k = r.find(name);
  if (k >= 0) {
    return k;
  }
  const auto colon = name.find(':');
  if (colon != std::string::npos) {
    k = r.find(name.substr(colon + 1));
  }
  if (k >= 0) {
    return k;
  }
  for (std::size_t m = 0; m < r.names.size(); ++m) {
    const auto c = r.names[m].find(':');
    if (c != std::string::npos && r.names[m].substr(c + 1) == name) {
      return static_cast<std::ptrdiff_t>(m);
    }
  }
  return -1;
}

}  // namespace

TEST_CASE("every recording-type file in shared/data is read or rejected naming the file") {
  std::size_t files = 0;
  std::size_t read = 0;
  for (const auto& e : fs::recursive_directory_iterator(test_support::data_dir())) {
    if (!e.is_regular_file()) {
      continue;
    }
    const std::string ext = lower(e.path().extension().string());
    if (ext != ".c3d" && ext != ".trc" && ext != ".csv") {
      continue;
    }
    ++files;
    const std::string path = e.path().string();
    INFO(path);
    try {
      const Recording r = io::read_recording(path);
      ++read;
      CHECK(r.names.size() == r.marker_count());
      CHECK(r.states.size() == r.frame_count() * r.marker_count());
      CHECK(!r.format.empty());
    } catch (const Error& err) {
      CHECK(std::string(err.what()).find(path) != std::string::npos);
    }
  }
  CHECK(files >= 60);
  CHECK(read >= files - 4);  // the empty, truncated and a few broken C3D files
}

TEST_CASE("text recordings match the SOURCES.md table (frames, markers, rate, missing, gaps)") {
  std::size_t checked = 0;
  for (const SourceRow& row : source_rows()) {
    const std::string ext = lower(fs::path(row.file).extension().string());
    if (ext != ".trc" && ext != ".csv" && row.file.find("gait-raw.c3d") == std::string::npos) {
      continue;
    }
    INFO(row.file);
    if (row.frames.empty()) {  // Truncated.trc
      CHECK_THROWS_WITH(io::read_recording(data_path(row.file)), Catch::Contains(row.file));
      continue;
    }
    const Recording r = io::read_recording(data_path(row.file));
    CHECK(r.format != "c3d");
    CHECK(std::to_string(r.frame_count()) == row.frames);
    CHECK(std::to_string(r.marker_count()) == row.markers);
    if (row.hz == "None") {
      CHECK(r.rate_hz == 0.0);
    } else {
      CHECK(r.rate_hz == Approx(std::stod(row.hz)).epsilon(1e-6));
    }
    double pct = 0.0;
    std::size_t gaps = 0;
    std::size_t longest = 0;
    char pc = 0;
    char s1 = 0;
    char s2 = 0;
    std::istringstream gs(row.gaps);
    gs >> pct >> pc >> s1 >> gaps >> s2 >> longest;
    REQUIRE(gs);
    const Visible v = visible_stats(r);
    CHECK(v.missing_percent == Approx(pct).margin(0.006));
    if (row.file.find("Unnamed") == std::string::npos &&
        row.file.find("dataWithNaNsOfDifferentCases") == std::string::npos) {
      CHECK(v.gaps == gaps);
      CHECK(v.longest == longest);
    }
    ++checked;
  }
  CHECK(checked >= 20);
}

TEST_CASE("TRC specifics on the real files") {
  SECTION("OpenSim CRLF file") {
    const Recording r =
        io::read_trc(data_path("opensim-org+opensim-core/OpenSim/Tests/shared/"
                               "gait10dof18musc_walk_CRLF_line_ending.trc"));
    CHECK(r.frame_count() == 10);
    CHECK(r.marker_count() == 41);
    CHECK(r.names[0] == "R.ASIS");
    CHECK(r.names[2] == "V.Sacral");
    CHECK(r.warnings.empty());
    for (const std::string& n : r.names) {
      CHECK(n.find('\r') == std::string::npos);
    }
  }
  SECTION("exponent notation in metres") {
    const Recording r =
        io::read_trc(data_path("opensim-org+opensim-core/OpenSim/Common/Test/dataWithEformat.trc"));
    CHECK(r.units_original == "m");
    CHECK(r.rate_hz == Approx(119.88012));
    // First row: -2.73E-01 7.46E-02 -1.57E+00 (m) = -273, 74.6, -1570 mm.
    CHECK(r.pos(0, 0).isApprox(Eigen::Vector3f(-273.0F, 74.6F, -1570.0F), 1e-5F));
  }
  SECTION("NaN in different cases and with spaces") {
    const Recording a = io::read_trc(
        data_path("opensim-org+opensim-core/OpenSim/Common/Test/dataWithNaNsOfDifferentCases.trc"));
    CHECK(host_sim::gap_stats(a).missing == 5);
    const Recording b = io::read_trc(
        data_path("opensim-org+opensim-core/OpenSim/Common/Test/dataWithNaNsWithSpaces.trc"));
    CHECK_FALSE(b.has(0, 0));  // "       NaN"
    CHECK(b.has(0, 1));
    CHECK(b.pos(0, 1).x() == Approx(1009.526917));
  }
  SECTION("Rajagopal: doubled tabs in the value row") {
    const Recording r = io::read_trc(data_path(
        "opensim-org+opensim-models/Pipelines/Rajagopal/ExpData/motion_capture_walk.trc"));
    CHECK(r.rate_hz == 100.0);
    CHECK(r.units_original == "mm");
    CHECK(r.marker_count() == 41);
    CHECK(r.warnings.empty());
    CHECK(r.pos(0, 0).isApprox(Eigen::Vector3f(-652.630F, 1529.542F, -94.520F)));
  }
  SECTION("AlanBug2: NumFrames disagrees with the rows, one warning") {
    const Recording r =
        io::read_trc(data_path("keenon+nimblephysics/data/osim/AlanBug2/step_width.trc"));
    CHECK(r.frame_count() == 501);
    REQUIRE(r.warnings.size() == 1);
    CHECK(r.warnings[0].find("NumFrames 27107") != std::string::npos);
  }
  SECTION("pyomeca comma TRC") {
    const Recording r = io::read_recording(data_path("pyomeca+pyomeca/tests/data/markers.trc"));
    CHECK(r.format == "trc");
    CHECK(r.marker_count() == 51);
    CHECK(r.frame_count() == 93);
    CHECK(r.names[0] == "ASISl");
    CHECK(r.pos(0, 0).isApprox(Eigen::Vector3f(733.7041F, 80.9832F, 191.8668F)));
  }
  SECTION("Truncated.trc and an empty .trc are rejected cleanly") {
    const std::string trunc =
        data_path("Biomechanical-ToolKit+BTKData/Input/TRCSamples/Truncated.trc");
    CHECK_THROWS_WITH(io::read_trc(trunc), Catch::Contains(trunc) && Catch::Contains("truncated"));
    // BTK's Empty.trc is the same 0-byte blob as its Empty.c3d.
    const std::string empty =
        data_path("Biomechanical-ToolKit+BTKData/Input/C3DSamples/others/Empty.c3d");
    CHECK_THROWS_WITH(io::read_trc(empty), Catch::Contains(empty) && Catch::Contains("empty"));
    CHECK_THROWS_WITH(io::read_recording(empty),
                      Catch::Contains(empty) && Catch::Contains("empty"));
  }
  SECTION("unlabeled cloud with changing row width") {
    const Recording r = io::read_trc(data_path(
        "Biomechanical-ToolKit+BTKData/Input/TRCSamples/10002-20130626160334-Unnamed.trc"));
    CHECK(r.marker_count() == 10);
    CHECK(r.names.front() == "*1");
    CHECK(r.names.back() == "*10");
    CHECK(r.rate_hz == 400.0);
  }
  SECTION("Knee.trc: trailing tabs, names with spaces trimmed, never-visible markers") {
    const Recording r =
        io::read_trc(data_path("Biomechanical-ToolKit+BTKData/Input/TRCSamples/Knee.trc"));
    CHECK(r.marker_count() == 71);
    CHECK(r.names[0] == "genou1_ NewMarker");
    CHECK(r.names[3] == "genou1_NewMarker3");
    std::size_t never = 0;
    for (std::size_t m = 0; m < r.marker_count(); ++m) {
      never += host_sim::gap_stats(r, m).never_visible ? 1U : 0U;
    }
    CHECK(never == 17);
  }
  SECTION("Gait.trc: NumMarkers 66 vs 33 names, unnamed extra columns ignored") {
    const Recording r =
        io::read_trc(data_path("Biomechanical-ToolKit+BTKData/Input/TRCSamples/Gait.trc"));
    CHECK(r.marker_count() == 33);
    CHECK(r.names[0] == "R.Shoulder");
    REQUIRE(r.warnings.size() == 2);
    CHECK(r.warnings[1].find("NumMarkers 66") != std::string::npos);
  }
}

TEST_CASE("Vicon.c3d and its Nexus CSV export agree within 0.01 mm with identical gaps") {
  const Recording c = io::read_recording(data_path("pyomeca+ezc3d-testFiles/Vicon.c3d"));
  const Recording v = io::read_recording(data_path("pyomeca+pyomeca/tests/data/markers.csv"));
  CHECK(c.format == "c3d");
  CHECK(v.format == "vicon-csv");
  REQUIRE(c.frame_count() == v.frame_count());
  REQUIRE(c.marker_count() == v.marker_count());
  CHECK(c.rate_hz == v.rate_hz);
  std::size_t bad = 0;
  for (std::size_t m = 0; m < v.marker_count(); ++m) {
    const std::ptrdiff_t k = find_marker(c, v.names[m]);
    INFO(v.names[m]);
    REQUIRE(k >= 0);
    const auto km = static_cast<std::size_t>(k);
    for (std::size_t f = 0; f < v.frame_count(); ++f) {
      if (c.has(f, km) != v.has(f, m)) {
        ++bad;
      } else if (v.has(f, m) && (c.pos(f, km) - v.pos(f, m)).cwiseAbs().maxCoeff() > 0.01F) {
        ++bad;
      }
    }
  }
  CHECK(bad == 0);
}

TEST_CASE("TRC twins of C3D files") {
  SECTION("test_walking.trc vs test_walking.c3d") {
    const Recording t = io::read_recording(
        data_path("opensim-org+opensim-core/OpenSim/Sandbox/MatlabScripts/test_walking.trc"));
    const Recording c = io::read_recording(
        data_path("opensim-org+opensim-core/OpenSim/Sandbox/MatlabScripts/test_walking.c3d"));
    REQUIRE(t.frame_count() == c.frame_count());
    REQUIRE(t.marker_count() == c.marker_count());
    CHECK(t.rate_hz == c.rate_hz);
    std::size_t bad = 0;
    for (std::size_t m = 0; m < t.marker_count(); ++m) {
      const std::ptrdiff_t k = find_marker(c, t.names[m]);
      INFO(t.names[m]);
      REQUIRE(k >= 0);
      for (std::size_t f = 0; f < t.frame_count(); ++f) {
        const auto km = static_cast<std::size_t>(k);
        if (t.has(f, m) != c.has(f, km) ||
            (t.has(f, m) && (t.pos(f, m) - c.pos(f, km)).cwiseAbs().maxCoeff() > 0.01F)) {
          ++bad;
        }
      }
    }
    CHECK(bad == 0);
  }
  SECTION("dataWithBlanksForMissingMarkers.trc vs walking5.c3d where both have data") {
    const Recording t = io::read_recording(data_path(
        "opensim-org+opensim-core/OpenSim/Common/Test/dataWithBlanksForMissingMarkers.trc"));
    const Recording c =
        io::read_recording(data_path("opensim-org+opensim-core/OpenSim/Tests/shared/walking5.c3d"));
    REQUIRE(t.marker_count() == c.marker_count());
    REQUIRE(t.frame_count() <= c.frame_count());
    // The TRC is an excerpt: find its frame offset in the C3D from one sample.
    std::size_t f0 = 0;
    std::size_t m0 = 0;
    bool found = false;
    for (std::size_t f = 0; f < t.frame_count() && !found; ++f) {
      for (std::size_t m = 0; m < t.marker_count() && !found; ++m) {
        if (t.has(f, m)) {
          f0 = f;
          m0 = m;
          found = true;
        }
      }
    }
    REQUIRE(found);
    const auto k0 = static_cast<std::size_t>(find_marker(c, t.names[m0]));
    std::ptrdiff_t offset = -1;
    for (std::size_t g = 0; g < c.frame_count(); ++g) {
      if (c.has(g, k0) && (c.pos(g, k0) - t.pos(f0, m0)).cwiseAbs().maxCoeff() < 0.01F) {
        offset = static_cast<std::ptrdiff_t>(g) - static_cast<std::ptrdiff_t>(f0);
        break;
      }
    }
    REQUIRE(offset >= 0);
    std::size_t both = 0;
    std::size_t bad = 0;
    for (std::size_t m = 0; m < t.marker_count(); ++m) {
      const std::ptrdiff_t k = find_marker(c, t.names[m]);
      REQUIRE(k >= 0);
      for (std::size_t f = 0; f < t.frame_count(); ++f) {
        const std::size_t g = f + static_cast<std::size_t>(offset);
        if (g >= c.frame_count() || !t.has(f, m) || !c.has(g, static_cast<std::size_t>(k))) {
          continue;
        }
        ++both;
        if ((t.pos(f, m) - c.pos(g, static_cast<std::size_t>(k))).cwiseAbs().maxCoeff() > 0.01F) {
          ++bad;
        }
      }
    }
    CHECK(both > 1000);
    CHECK(bad == 0);
  }
}

TEST_CASE("real TRC -> TRC round trips keep every sample bit-exact") {
  for (const char* rel : {"opensim-org+opensim-core/OpenSim/Common/Test/dataWithNaNsWithSpaces.trc",
                          "Biomechanical-ToolKit+BTKData/Input/TRCSamples/Gait.trc",
                          "keenon+nimblephysics/data/osim/WeirdFormatTests/markers.trc",
                          "pyomeca+pyomeca/tests/data/markers.trc"}) {
    INFO(rel);
    const Recording a = io::read_recording(data_path(rel));
    const Recording b = io::read_trc_text(io::write_trc_text(a), "rt.trc");
    CHECK(b.names == a.names);
    CHECK(b.rate_hz == a.rate_hz);
    CHECK(b.first_frame == a.first_frame);
    require_same_samples(a, b, 0.0F, true);
  }
}

TEST_CASE("real C3D -> TRC -> C3D keeps names, rate, samples; TRC turns filled into measured") {
  const fs::path tmp =
      fs::temp_directory_path() / ("gapless_text_io_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  for (const char* rel :
       {"opensim-org+opensim-core/OpenSim/Tests/shared/walking5.c3d",
        "Biomechanical-ToolKit+BTKData/Input/C3DSamples/c3d.org/sample01/Eb015pr.c3d",
        "surenkum+c3d_to_xyz/01_01.c3d",
        "kineticstoolkit+kineticstoolkit/data/kinematics_basket_sprint.c3d"}) {
    INFO(rel);
    const Recording a = io::read_recording(data_path(rel));
    const std::string trc = (tmp / "a.trc").string();
    const std::string c3d = (tmp / "b.c3d").string();
    io::write_recording(a, trc);
    const Recording t = io::read_recording(trc);
    io::write_recording(t, c3d);
    const Recording b = io::read_recording(c3d);
    CHECK(t.names == a.names);
    CHECK(b.names == a.names);
    CHECK(b.rate_hz == Approx(a.rate_hz).epsilon(1e-6));
    CHECK(t.rate_hz == a.rate_hz);
    // TRC holds missing vs present only; C3D read back keeps what the TRC held.
    require_same_samples(a, t, 0.0F, false);
    require_same_samples(t, b, 1e-3F, true);
    for (const SampleState s : t.states) {
      REQUIRE(s != SampleState::kFilled);
    }
  }
  fs::remove_all(tmp);
}
