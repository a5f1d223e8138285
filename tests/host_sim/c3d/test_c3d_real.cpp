// C3D reader against the real recordings in ../shared/data (see its SOURCES.md): the same data
// in several encodings must agree, every .c3d is read or rejected with a named error, odd files
// give the counts SOURCES.md documents, and real files survive a write/read round trip.
#include <algorithm>
#include <bit>
#include <catch2/catch.hpp>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "c3d_compare.hpp"
#include "data_dir.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/c3d.hpp"

using host_sim::Recording;
using host_sim::SampleState;
using host_sim::io::read_c3d;

namespace {

const std::string kBtk = "Biomechanical-ToolKit+BTKData/Input/C3DSamples/";

Recording load(const std::string& rel) {
  return read_c3d(test_support::data_path(rel));
}

std::vector<std::uint8_t> file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool has_warning(const Recording& r, const std::string& part) {
  return std::any_of(r.warnings.begin(), r.warnings.end(),
                     [&](const std::string& w) { return w.find(part) != std::string::npos; });
}

double missing_pct(const Recording& r) {
  const auto n = std::count(r.states.begin(), r.states.end(), SampleState::kMissing);
  return r.states.empty() ? 0.0
                          : 100.0 * static_cast<double>(n) / static_cast<double>(r.states.size());
}

// Largest coordinate difference between two recordings of the same data, and whether their
// validity masks are identical.
struct Diff {
  bool same_shape = false;
  bool same_mask = false;
  double max_abs_mm = 0.0;
};

Diff compare(const Recording& a, const Recording& b) {
  Diff d;
  d.same_shape = a.frame_count() == b.frame_count() && a.marker_count() == b.marker_count() &&
                 a.names == b.names;
  if (!d.same_shape) {
    return d;
  }
  d.same_mask = true;
  for (std::size_t i = 0; i < a.states.size(); ++i) {
    if (a.has(i / a.marker_count(), i % a.marker_count()) !=
        b.has(i / b.marker_count(), i % b.marker_count())) {
      d.same_mask = false;
    }
    if (a.states[i] == SampleState::kMissing || b.states[i] == SampleState::kMissing) {
      continue;
    }
    for (std::size_t k = 0; k < 3; ++k) {
      d.max_abs_mm = std::max(
          d.max_abs_mm, std::fabs(static_cast<double>(a.xyz_mm[3 * i + k] - b.xyz_mm[3 * i + k])));
    }
  }
  return d;
}

// |POINT:SCALE| of an Intel int16 file, read straight from its header (bytes 12..15).
float intel_header_scale(const std::string& rel) {
  const std::vector<std::uint8_t> b = file_bytes(test_support::data_path(rel));
  REQUIRE(b.size() >= 512);
  const std::uint32_t bits = std::uint32_t{b[12]} | (std::uint32_t{b[13]} << 8) |
                             (std::uint32_t{b[14]} << 16) | (std::uint32_t{b[15]} << 24);
  return std::fabs(std::bit_cast<float>(bits));
}

}  // namespace

TEST_CASE("c3d.org sample01: six encodings of Eb015 give the same data") {
  const std::string dir = kBtk + "c3d.org/sample01/";
  const Recording ref = load(dir + "Eb015pi.c3d");
  REQUIRE(ref.frame_count() == 450);
  REQUIRE(ref.marker_count() == 26);
  CHECK(missing_pct(ref) == Approx(1.93).margin(0.01));
  const char* expected_proc[] = {"intel", "intel", "mips", "mips", "dec", "dec"};
  const char* expected_enc[] = {"int16", "float", "int16", "float", "int16", "float"};
  int k = 0;
  for (const char* v : {"pi", "pr", "si", "sr", "vi", "vr"}) {
    CAPTURE(v);
    const Recording r = load(dir + "Eb015" + v + ".c3d");
    CHECK(r.processor == expected_proc[k]);
    CHECK(r.point_encoding == expected_enc[k]);
    ++k;
    CHECK(r.rate_hz == Approx(50.0));
    const Diff d = compare(ref, r);
    REQUIRE(d.same_shape);
    CHECK(d.same_mask);
    CHECK(d.max_abs_mm <= 1e-4);
    CHECK(r.states == ref.states);
  }
}

TEST_CASE("c3d.org sample02: int and real files agree within one int16 quantum") {
  const std::string dir = kBtk + "c3d.org/sample02/";
  const float quantum = intel_header_scale(dir + "pc_int.c3d");
  REQUIRE(quantum > 0.0F);
  const Recording ref = load(dir + "pc_int.c3d");
  REQUIRE(ref.frame_count() == 89);
  REQUIRE(ref.marker_count() == 36);
  CHECK(missing_pct(ref) == Approx(7.12).margin(0.01));
  for (const char* f :
       {"DEC_INT.C3D", "Dec_real.c3d", "pc_real.c3d", "sgi_int.c3d", "sgi_real.c3d"}) {
    CAPTURE(f);
    const Recording r = load(dir + f);
    const Diff d = compare(ref, r);
    REQUIRE(d.same_shape);
    CHECK(d.same_mask);
    CHECK(d.max_abs_mm <= static_cast<double>(quantum) * 1.0001);
  }
  // sgi_int's LABELS link points past the section: labels still come out right, with a warning.
  CHECK(has_warning(load(dir + "sgi_int.c3d"), "LABELS links to byte"));
}

TEST_CASE("kineticstoolkit tennis serve: the NaN copy equals the original where it has data") {
  const std::string dir = "kineticstoolkit+kineticstoolkit/data/";
  const Recording full = load(dir + "kinematics_tennis_serve.c3d");
  const Recording nan = load(dir + "kinematics_tennis_serve_nan.c3d");
  REQUIRE(full.frame_count() == 1092);
  REQUIRE(full.marker_count() == 39);
  REQUIRE(nan.frame_count() == full.frame_count());
  REQUIRE(nan.names == full.names);
  CHECK(full.units_original == "m");
  CHECK(missing_pct(full) == 0.0);
  CHECK(missing_pct(nan) == Approx(0.34).margin(0.01));
  // Every sample the NaN copy has equals the original; its NaN samples are missing (zeroed).
  std::size_t compared = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < nan.states.size(); ++i) {
    if (nan.states[i] == SampleState::kMissing) {
      CHECK(nan.xyz_mm[3 * i] == 0.0F);
      continue;
    }
    ++compared;
    for (std::size_t k = 0; k < 3; ++k) {
      worst = std::max(
          worst, std::fabs(static_cast<double>(nan.xyz_mm[3 * i + k] - full.xyz_mm[3 * i + k])));
    }
  }
  CHECK(compared > 0);
  CHECK(worst <= 1e-3);  // both files are float metres -> mm; equal to float rounding
}

TEST_CASE("every .c3d in the data folder is read or rejected with an error naming it") {
  std::size_t read = 0;
  std::size_t rejected = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(test_support::data_dir())) {
    if (!e.is_regular_file()) {
      continue;
    }
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (ext != ".c3d") {
      continue;
    }
    const std::string path = e.path().string();
    CAPTURE(path);
    try {
      const Recording r = read_c3d(path);
      CHECK(r.format == "c3d");
      CHECK(r.names.size() == r.marker_count());
      CHECK(r.states.size() == r.frame_count() * r.marker_count());
      // The same bytes from memory give the same recording (file reads go in chunks).
      const std::vector<std::uint8_t> b = file_bytes(path);
      const Recording m = host_sim::io::read_c3d_bytes(b.data(), b.size(), path);
      CHECK(m.states == r.states);
      CHECK(m.xyz_mm == r.xyz_mm);
      ++read;
    } catch (const host_sim::Error& err) {
      const std::string what = err.what();
      CHECK(what.rfind(path + ": ", 0) == 0);
      CHECK(what.find('\n') == std::string::npos);
      ++rejected;
    }
  }
  CHECK(read >= 40);
  CHECK(rejected == 2);  // Empty.c3d and the CSV named gait-raw.c3d
}

TEST_CASE("odd files: what SOURCES.md documents") {
  struct Expect {
    std::string rel;
    std::size_t markers;
    std::size_t frames;
    double rate_hz;
    double missing_pct;  // < 0: not checked
  };
  const std::vector<Expect> cases = {
      {kBtk + "others/badParameterOffset.c3d", 41, 111, 250.0, 4.88},
      {kBtk + "others/mocap36.c3d", 36, 1380, 100.0, 16.59},
      {kBtk + "others/parameterOverflow.c3d", 106, 101, 100.0, 100.0},
      {kBtk + "others/FunctionalStatic.c3d", 104, 655, 120.0, 30.77},
      {kBtk + "c3d.org/sample13/Dance.c3d", 40, 499, 65.0533447265625, 0.0},
      {kBtk + "c3d.org/sample18/bad_parameter_section.c3d", 45, 332, 120.0, 40.46},
      {kBtk + "c3d.org/sample20/phasespace_sample.c3d", 40, 701, 30.0, 4.57},
      {kBtk + "c3d.org/sample21/sample21.c3d", 14, 574, 60.0, 0.0},
      {kBtk + "PiG/PiG_Calibration-FlatFoot-Hole.c3d", 177, 300, 100.0, 37.31},
      {kBtk + "PiG/PiG_Motion-FlatFoot-Full.c3d", 113, 315, 100.0, 0.59},
      {"keenon+nimblephysics/data/osim/P04_MarkerCrash/1.5mps_05.c3d", 0, 189, 200.0, -1},
      {"pyomeca+ezc3d-testFiles/C3DRotationExample.c3d", 0, 0, 85.0, -1},
      {"pyomeca+ezc3d-testFiles/Optotrak.c3d", 54, 29, 30.0, 3.77},
      {"pyomeca+ezc3d-testFiles/read_NOTworking2.c3d", 23, 670, 25.0, 0.0},
      {"pyomeca+ezc3d-testFiles/Vicon.c3d", 51, 580, 100.0, 1.03},
      {"aclouthier+auto-marker-label/data/S09_KneeltoRun02.c3d", 75, 1479, 240.0, 6.46},
      {"surenkum+c3d_to_xyz/01_01.c3d", 42, 2751, 120.0, 2.40},
      {"keenon+nimblephysics/data/c3d/nick_freeform_001.c3d", 53, 1101, 120.0, 6.64},
      {"opensim-org+opensim-core/OpenSim/Tests/shared/walking2.c3d", 44, 1249, 250.0, 50.16},
      {"kineticstoolkit+kineticstoolkit/data/kinematics_basket_sprint.c3d", 26, 3678, 120.0, 38.76},
  };
  for (const Expect& e : cases) {
    CAPTURE(e.rel);
    const Recording r = load(e.rel);
    CHECK(r.marker_count() == e.markers);
    CHECK(r.frame_count() == e.frames);
    CHECK(r.rate_hz == Approx(e.rate_hz));
    if (e.missing_pct >= 0.0) {
      CHECK(missing_pct(r) == Approx(e.missing_pct).margin(0.01));
    }
  }
  // Specific behaviours.
  const Recording dance = load(kBtk + "c3d.org/sample13/Dance.c3d");
  CHECK(has_warning(dance, "DATA_START is 0"));
  CHECK(has_warning(dance, "file holds 499 frames"));
  const Recording opto = load("pyomeca+ezc3d-testFiles/Optotrak.c3d");
  CHECK(has_warning(opto, "file holds 29 frames"));
  CHECK(load(kBtk + "c3d.org/sample20/phasespace_sample.c3d").names[0] == "Point1");
  const Recording unl = load("aclouthier+auto-marker-label/data/S09_KneeltoRun02.c3d");
  CHECK(unl.names[0] == "*0");
  const Recording dec = load("pyomeca+ezc3d-testFiles/read_NOTworking2.c3d");
  CHECK(dec.processor == "dec");
  CHECK(dec.point_encoding == "int16");
  CHECK(dec.first_frame == 0);
  const Recording ktk = load("kineticstoolkit+kineticstoolkit/data/kinematics_tennis_serve.c3d");
  CHECK(ktk.vendor.find("OptiTrack") != std::string::npos);
  const Recording pig = load(kBtk + "PiG/PiG_Motion-FlatFoot-Full.c3d");
  CHECK(pig.first_frame == 148);
  CHECK(pig.find("LAnkleAngles") == -1);  // a model output, not a marker
  // Unreadable ones.
  for (const char* rel : {"Biomechanical-ToolKit+BTKData/Input/C3DSamples/others/Empty.c3d",
                          "mgb45+MoGapFill/gait-raw.c3d"}) {
    const std::string path = test_support::data_path(rel);
    CHECK_THROWS_WITH(read_c3d(path), Catch::Matchers::StartsWith(path + ": "));
  }
}

TEST_CASE("real files survive a C3D -> C3D round trip") {
  for (const std::string& rel :
       {kBtk + "c3d.org/sample01/Eb015vi.c3d", kBtk + "others/FunctionalStatic.c3d",
        kBtk + "PiG/PiG_Calibration-FlatFoot-Hole.c3d",
        std::string("kineticstoolkit+kineticstoolkit/data/kinematics_basket_sprint.c3d"),
        std::string("opensim-org+opensim-core/OpenSim/Tests/shared/walking2.c3d"),
        std::string("yz-cnsdqz+dynamic_clustering/ActionSegmentation_Pose/HDM05-Parser/data/"
                    "HDM_dg_06-03_03_120.c3d")}) {
    CAPTURE(rel);
    const Recording r = load(rel);
    const std::vector<std::uint8_t> bytes = host_sim::io::write_c3d_bytes(r);
    const Recording back = host_sim::io::read_c3d_bytes(bytes.data(), bytes.size(), "rt.c3d");
    CHECK(back.warnings.empty());
    c3d_test::require_round_trip(r, back, bytes);
  }
}
