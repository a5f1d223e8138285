// Text readers/writers on hand-written inputs (no real data needed) and the committed fuzz
// regressions. The Qualisys TSV sample below was WRITTEN BY US from the QTM export format as
// documented by Qualisys (there is no real QTM file in shared/data).
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "host_sim/error.hpp"
#include "host_sim/io/recording_io.hpp"
#include "host_sim/io/text_formats.hpp"
#include "host_sim/io/trc.hpp"

using host_sim::Error;
using host_sim::Recording;
using host_sim::SampleState;
namespace io = host_sim::io;

namespace {

const char* const kTrcHeader =
    "PathFileType\t4\t(X/Y/Z)\tt.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
    "OrigNumFrames\n"
    "100\t100\t3\t2\tmm\t100\t1\t3\n"
    "Frame#\tTime\tA\t\t\tB\t\t\n"
    "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
    "\n";

Recording make_recording(std::size_t frames, std::size_t markers) {
  Recording r;
  r.rate_hz = 200.0;
  r.first_frame = 7;
  for (std::size_t m = 0; m < markers; ++m) {
    r.names.push_back("M " + std::to_string(m));
  }
  r.resize(frames, markers);
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t m = 0; m < markers; ++m) {
      if ((f + 3 * m) % 7 == 0) {
        continue;  // a gap
      }
      const auto x = static_cast<float>(std::sin(0.01 * static_cast<double>(f + m)) * 1234.567);
      r.set(f, m, Eigen::Vector3f(x, -x / 3.0F, 1e-3F * static_cast<float>(f)),
            (f % 5 == 0) ? SampleState::kFilled : SampleState::kMeasured);
    }
  }
  return r;
}

}  // namespace

TEST_CASE("TRC: empty cells, NaN spellings, zeros and trailing fields are missing") {
  const std::string text = std::string(kTrcHeader) +
                           "1\t0.00\t1\t2\t3\t\t\t\n"
                           "2\t0.01\t NaN \tnan\t-NAN\t4.5e1\t+5\t6E-1\n"
                           "3\t0.02\t0\t0\t0\t7\t8\n";
  const Recording r = io::read_trc_text(text, "t.trc");
  REQUIRE(r.frame_count() == 3);
  REQUIRE(r.marker_count() == 2);
  CHECK(r.names == std::vector<std::string>{"A", "B"});
  CHECK(r.rate_hz == 100.0);
  CHECK(r.first_frame == 1);
  CHECK(r.has(0, 0));
  CHECK(r.pos(0, 0).isApprox(Eigen::Vector3f(1, 2, 3)));
  CHECK_FALSE(r.has(0, 1));  // empty cells
  CHECK_FALSE(r.has(1, 0));  // NaN spellings with spaces
  CHECK(r.pos(1, 1).isApprox(Eigen::Vector3f(45.0F, 5.0F, 0.6F)));
  CHECK_FALSE(r.has(2, 0));  // exact zeros
  CHECK_FALSE(r.has(2, 1));  // trailing field left off
  CHECK(r.warnings.empty());

  const Recording keep = io::read_trc_text(text, "t.trc", io::TrcReadOptions{false});
  CHECK(keep.has(2, 0));
  CHECK(keep.pos(2, 0).norm() == 0.0F);
}

TEST_CASE("TRC: CRLF, comma delimiter, doubled tabs in the value row, metres") {
  std::string text =
      "PathFileType,4,(X/Y/Z),c.trc,,,\r\n"
      "DataRate,CameraRate,NumFrames,NumMarkers,Units,OrigDataRate,OrigDataStartFrame,"
      "OrigNumFrames,,,\r\n"
      "50,50,9,1,m,50,10,9,,,\r\n"
      "Frame#,Time,P,,,\r\n"
      ",,X1,Y1,Z1\r\n"
      "\r\n"
      "10,0.0,0.001,0.002,-0.5\r\n"
      "11,0.02,0.1,0.2,0.3\r\n";
  Recording r = io::read_trc_text(text, "c.trc");
  REQUIRE(r.frame_count() == 2);
  CHECK(r.units_original == "m");
  CHECK(r.first_frame == 10);
  CHECK(r.rate_hz == 50.0);
  CHECK(r.pos(0, 0).isApprox(Eigen::Vector3f(1.0F, 2.0F, -500.0F)));
  REQUIRE(r.warnings.size() == 1);  // NumFrames 9 vs 2 rows, said once
  CHECK(r.warnings[0].find("NumFrames") != std::string::npos);

  const std::string doubled =
      "PathFileType  4\t(X/Y/Z) x\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
      "OrigNumFrames\n"
      "  100.0\t\t  100.0\t\t    1\t\t     1\t\t mm\t  100.0\t      1\t    1\n"
      "Frame#\tTime\tQ\t\t\n"
      "\t\tX1\tY1\tZ1\n"
      "\n"
      "1\t0.0\t1\t2\t3\n";
  r = io::read_trc_text(doubled, "d.trc");
  CHECK(r.rate_hz == 100.0);
  CHECK(r.units_original == "mm");
  CHECK(r.warnings.empty());
}

TEST_CASE("TRC: unlabeled cloud takes the widest row, names *1..*n") {
  const std::string text =
      "PathFileType\t4\t(X/Y/Z)\tu.trc\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
      "OrigNumFrames\n"
      "400\t400\t3\t0\tmm\t400\t1\t3\n"
      "Frame#\tTime\t\n"
      "\t\t\n"
      "\n"
      "1\t0.000\t\n"
      "2\t0.0025\t1\t2\t3\t4\t5\t6\t\n"
      "3\t0.005\t1\t2\t3\n";
  const Recording r = io::read_trc_text(text, "u.trc");
  REQUIRE(r.marker_count() == 2);
  CHECK(r.names == std::vector<std::string>{"*1", "*2"});
  CHECK_FALSE(r.has(0, 0));
  CHECK(r.has(1, 1));
  CHECK(r.has(2, 0));
  CHECK_FALSE(r.has(2, 1));
  REQUIRE(r.warnings.size() == 1);
  CHECK(r.warnings[0].find("unlabeled") != std::string::npos);
}

TEST_CASE("TRC: truncated, empty and garbage input are rejected with the file name") {
  CHECK_THROWS_AS(io::read_trc_text("", "e.trc"), Error);
  CHECK_THROWS_WITH(
      io::read_trc_text("PathFileType\t4\t(X/Y/Z)\tBTK\t\nDataRate\tCameraRate\n", "trunc.trc"),
      Catch::Contains("trunc.trc") && Catch::Contains("truncated"));
  CHECK_THROWS_WITH(io::read_trc_text(std::string(kTrcHeader) + "1\t0\t1\t2\tabc\n", "g.trc"),
                    Catch::Contains("g.trc:7") && Catch::Contains("not a number"));
  CHECK_THROWS_WITH(io::read_trc_text(std::string(kTrcHeader) + "1\t0\t1\t2\t1e300\n", "big.trc"),
                    Catch::Contains("out of range"));
  CHECK_THROWS_AS(io::read_trc_text("hello\nworld\n", "h.trc"), Error);
}

TEST_CASE("TRC writer: OpenSim's strict dialect, empty cells, never NaN") {
  Recording r = make_recording(4, 3);
  r.set_missing(1, 2);
  const std::string text = io::write_trc_text(r, "out.trc");
  std::istringstream in(text);
  std::string l1, l2, l3, l4, l5, l6, row1, row2;
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  std::getline(in, l4);
  std::getline(in, l5);
  std::getline(in, l6);
  std::getline(in, row1);
  std::getline(in, row2);
  CHECK(l1 == "PathFileType\t4\t(X/Y/Z)\tout.trc");
  CHECK(l2 ==
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
        "OrigNumFrames");
  CHECK(l3 == "200\t200\t4\t3\tmm\t200\t7\t4");
  CHECK(l4 == "Frame#\tTime\tM 0\t\t\tM 1\t\t\tM 2\t\t");
  CHECK(l5 == "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3");
  CHECK(l6.empty());
  CHECK(row1.rfind("7\t0\t", 0) == 0);
  CHECK(row2.size() >= 3);
  CHECK(row2.substr(row2.size() - 3) == "\t\t\t");  // marker 2 missing in frame 1
  CHECK(text.find("NaN") == std::string::npos);
  CHECK(text.find("nan") == std::string::npos);
  std::size_t tabs = 0;
  for (const char c : row2) {
    tabs += c == '\t' ? 1U : 0U;
  }
  CHECK(tabs == 2 + 3 * 3 - 1);
}

TEST_CASE("TRC round trip keeps names, rate, samples bit-exact and missing states") {
  const Recording a = make_recording(50, 5);
  const Recording b = io::read_trc_text(io::write_trc_text(a), "rt.trc");
  REQUIRE(b.frame_count() == a.frame_count());
  REQUIRE(b.marker_count() == a.marker_count());
  CHECK(b.names == a.names);
  CHECK(b.rate_hz == a.rate_hz);
  CHECK(b.first_frame == a.first_frame);
  CHECK(b.warnings.empty());
  for (std::size_t f = 0; f < a.frame_count(); ++f) {
    for (std::size_t m = 0; m < a.marker_count(); ++m) {
      REQUIRE(b.has(f, m) == a.has(f, m));
      if (a.has(f, m)) {
        // TRC has no "filled" state: filled samples come back as measured.
        CHECK(b.state(f, m) == SampleState::kMeasured);
        CHECK(b.pos(f, m) == a.pos(f, m));  // shortest round-trip text: bit-exact floats
      }
    }
  }
}

TEST_CASE("wide CSV round trip, quoted names, rate from the Time column") {
  Recording a = make_recording(30, 3);
  a.names[1] = "has,comma \"q\"";
  const std::string text = io::write_wide_csv_text(a);
  CHECK(text.rfind("Frame,Time,M 0_X,M 0_Y,M 0_Z,\"has,comma \"\"q\"\"_X\"", 0) == 0);
  CHECK(io::sniff_format(text) == io::FileFormat::kWideCsv);
  const Recording b = io::read_recording_bytes(text, "w.csv");
  CHECK(b.format == "wide-csv");
  CHECK(b.names == a.names);
  CHECK(b.rate_hz == Approx(a.rate_hz).epsilon(1e-9));
  CHECK(b.first_frame == a.first_frame);
  for (std::size_t f = 0; f < a.frame_count(); ++f) {
    for (std::size_t m = 0; m < a.marker_count(); ++m) {
      REQUIRE(b.has(f, m) == a.has(f, m));
      if (a.has(f, m)) {
        CHECK(b.pos(f, m) == a.pos(f, m));
      }
    }
  }
}

TEST_CASE("Vicon Nexus CSV: Trajectories section after Devices, stops at the blank line") {
  const std::string text =
      "Devices\n200\n,,Force Plate 1,,\nFrame,Sub Frame,Fx,Fy,Fz\n,,N,N,N\n1,0,1,2,3\n\n"
      "Trajectories\r\n"
      "100\r\n"
      ",,sub:LASI,,,sub:RASI,,\r\n"
      "Frame,Sub Frame,X,Y,Z,X,Y,Z\r\n"
      ",,mm,mm,mm,mm,mm,mm\r\n"
      "5,0,1.5,2.5,3.5,,,\r\n"
      "6,0,1.6,2.6,3.6,4,5,6\r\n"
      "\r\n"
      "Model Outputs\r\n100\r\n";
  CHECK(io::sniff_format(text) == io::FileFormat::kViconCsv);
  const Recording r = io::read_vicon_csv_text(text, "v.csv");
  CHECK(r.format == "vicon-csv");
  CHECK(r.rate_hz == 100.0);
  CHECK(r.first_frame == 5);
  REQUIRE(r.frame_count() == 2);
  CHECK(r.names == std::vector<std::string>{"sub:LASI", "sub:RASI"});
  CHECK(r.pos(0, 0).isApprox(Eigen::Vector3f(1.5F, 2.5F, 3.5F)));
  CHECK_FALSE(r.has(0, 1));
  CHECK(r.pos(1, 1).isApprox(Eigen::Vector3f(4, 5, 6)));
  CHECK_THROWS_WITH(io::read_vicon_csv_text("Trajectories\n", "t.csv"),
                    Catch::Contains("t.csv") && Catch::Contains("truncated"));
}

TEST_CASE("Qualisys TSV (sample written by us from the QTM format): header, names, 0 = missing") {
  // Written by the gapless authors following QTM's documented TSV layout: KEY<TAB>value lines,
  // MARKER_NAMES, TRAJECTORY_TYPES, then a column header line and Frame/Time columns (QTM 2.9+).
  const std::string qtm =
      "NO_OF_FRAMES\t3\n"
      "NO_OF_CAMERAS\t8\n"
      "NO_OF_MARKERS\t2\n"
      "FREQUENCY\t240\n"
      "NO_OF_ANALOG\t0\n"
      "ANALOG_FREQUENCY\t0\n"
      "DESCRIPTION\t--\n"
      "TIME_STAMP\t2019-05-21, 10:11:12.123\t8512.34567\n"
      "DATA_INCLUDED\t3D\n"
      "MARKER_NAMES\tL_ASIS\tR_ASIS\n"
      "TRAJECTORY_TYPES\tMeasured\tGap-filled\n"
      "Frame\tTime\tL_ASIS X\tL_ASIS Y\tL_ASIS Z\tR_ASIS X\tR_ASIS Y\tR_ASIS Z\n"
      "1\t0.00000\t101.234\t-52.100\t950.000\t0.000\t0.000\t0.000\n"
      "2\t0.00417\t101.300\t-52.000\t951.000\t220.5\t-40.25\t948.125\n"
      "3\t0.00833\t\t\t\t221.0\t-40.0\t947.0\n";
  CHECK(io::sniff_format(qtm) == io::FileFormat::kQualisysTsv);
  const Recording r = io::read_qualisys_tsv_text(qtm, "q.tsv");
  CHECK(r.format == "qualisys-tsv");
  CHECK(r.rate_hz == 240.0);
  CHECK(r.first_frame == 1);
  CHECK(r.names == std::vector<std::string>{"L_ASIS", "R_ASIS"});
  REQUIRE(r.frame_count() == 3);
  CHECK(r.pos(0, 0).isApprox(Eigen::Vector3f(101.234F, -52.1F, 950.0F)));
  CHECK_FALSE(r.has(0, 1));  // 0,0,0
  CHECK(r.pos(1, 1).isApprox(Eigen::Vector3f(220.5F, -40.25F, 948.125F)));
  CHECK_FALSE(r.has(2, 0));  // empty
  CHECK(r.warnings.empty());

  // QTM 2.x: no column header, no Frame/Time columns.
  const std::string old =
      "NO_OF_FRAMES\t2\nNO_OF_CAMERAS\t4\nNO_OF_MARKERS\t1\nFREQUENCY\t120\nNO_OF_ANALOG\t0\n"
      "ANALOG_FREQUENCY\t0\nDESCRIPTION\t--\nTIME_STAMP\t2004-01-12, 15:02:59\nDATA_INCLUDED\t3D\n"
      "MARKER_NAMES\thead\n"
      "1.000\t2.000\t3.000\n"
      "0.000\t0.000\t0.000\n";
  const Recording o = io::read_qualisys_tsv_text(old, "old.tsv");
  REQUIRE(o.frame_count() == 2);
  CHECK(o.pos(0, 0).isApprox(Eigen::Vector3f(1, 2, 3)));
  CHECK_FALSE(o.has(1, 0));
}

TEST_CASE("headerless CSV: M1..Mn, rate unknown with a warning") {
  const std::string text = "1,2,3,4,5,6\nNaN,NaN,NaN,7,8,9\n1.5,2.5,3.5,,,\n";
  CHECK(io::sniff_format(text) == io::FileFormat::kHeaderlessCsv);
  const Recording r = io::read_recording_bytes(text, "gait-raw.c3d");  // a CSV named .c3d
  CHECK(r.format == "csv");
  CHECK(r.rate_hz == 0.0);
  CHECK(r.names == std::vector<std::string>{"M1", "M2"});
  REQUIRE(r.frame_count() == 3);
  CHECK_FALSE(r.has(1, 0));
  CHECK_FALSE(r.has(2, 1));
  CHECK(r.pos(1, 1).isApprox(Eigen::Vector3f(7, 8, 9)));
  REQUIRE(r.warnings.size() == 2);
  CHECK(r.warnings[0].find("named .c3d") != std::string::npos);
  CHECK(r.warnings[1].find("rate unknown") != std::string::npos);
}

TEST_CASE("dispatch: unknown content and extensions are rejected with the file name") {
  CHECK_THROWS_WITH(io::read_recording_bytes("", "z.trc"), Catch::Contains("z.trc"));
  CHECK_THROWS_WITH(io::read_recording_bytes("just some words\n", "w.txt"),
                    Catch::Contains("w.txt") && Catch::Contains("unrecognised"));
  CHECK_THROWS_WITH(io::write_recording(make_recording(2, 1), "/tmp/x.json"),
                    Catch::Contains("unknown output extension"));
  CHECK_THROWS_WITH(io::read_recording("/nonexistent/dir/f.trc"),
                    Catch::Contains("/nonexistent/dir/f.trc") && Catch::Contains("cannot open"));
}

TEST_CASE("committed fuzz regressions are read or rejected with host_sim::Error") {
  namespace fs = std::filesystem;
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(TEXT_IO_REGRESSION_DIR)) {
    if (!e.is_regular_file() || e.path().filename().string().rfind("README", 0) == 0) {
      continue;
    }
    std::ifstream in(e.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    INFO(e.path().string());
    ++n;
    for (const auto reader : {0, 1, 2, 3, 4, 5}) {
      try {
        switch (reader) {
          case 0:
            (void)io::read_trc_text(bytes, "r");
            break;
          case 1:
            (void)io::read_vicon_csv_text(bytes, "r");
            break;
          case 2:
            (void)io::read_qualisys_tsv_text(bytes, "r");
            break;
          case 3:
            (void)io::read_headerless_csv_text(bytes, "r");
            break;
          case 4:
            (void)io::read_wide_csv_text(bytes, "r");
            break;
          default:
            if (io::sniff_format(bytes) != io::FileFormat::kC3d) {
              (void)io::read_recording_bytes(bytes, "r.trc");
            }
        }
      } catch (const Error&) {
        // rejected cleanly
      }
    }
  }
  CHECK(n >= 1);
}
