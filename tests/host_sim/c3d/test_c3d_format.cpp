// C3D reader rules on hand-built files (every byte known) and writer round trips on synthetic
// recordings, including >255 markers (LABELS2) and >65535 frames (LONG_FRAMES).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "c3d_builder.hpp"
#include "c3d_compare.hpp"
#include "host_sim/error.hpp"
#include "host_sim/io/c3d.hpp"

using c3d_test::Builder;
using c3d_test::Proc;
using host_sim::Recording;
using host_sim::SampleState;
using host_sim::io::read_c3d_bytes;

namespace {

Recording read(const std::vector<std::uint8_t>& b, const host_sim::io::C3dReadOptions& o = {}) {
  return read_c3d_bytes(b.data(), b.size(), "test.c3d", o);
}

bool has_warning(const Recording& r, const std::string& part) {
  for (const std::string& w : r.warnings) {
    if (w.find(part) != std::string::npos) {
      return true;
    }
  }
  return false;
}

// A two-point, three-frame float or int file in the given processor format.
Builder small(Proc proc, bool is_float) {
  Builder b(proc);
  auto& s = b.spec();
  s.points = 2;
  s.first = 1;
  s.last = 3;
  s.scale = is_float ? -0.5F : 0.5F;
  s.rate = 120.0F;
  b.int16("POINT", "USED", {2});
  b.real("POINT", "SCALE", {s.scale});
  b.real("POINT", "RATE", {120.0F});
  b.int16("POINT", "FRAMES", {3});
  b.text("POINT", "LABELS", {"A", "B"});
  b.text("POINT", "UNITS", {"mm"});
  for (int f = 0; f < 3; ++f) {
    b.point(static_cast<float>(100 + f), -200.0F, 300.0F, static_cast<float>((5 << 8) | 3));
    b.point(static_cast<float>(f), 7.0F, 8.0F, f == 1 ? -1.0F : 0.0F);
  }
  return b;
}

}  // namespace

TEST_CASE("VAX F-float encoding of 1.0 is the known byte pattern") {
  std::vector<std::uint8_t> out;
  c3d_test::Enc{Proc::kDec}.f32(out, 1.0F);
  REQUIRE(out == std::vector<std::uint8_t>{0x80, 0x40, 0x00, 0x00});
}

TEST_CASE("the three processor types and both encodings decode the same samples") {
  for (const Proc proc : {Proc::kIntel, Proc::kDec, Proc::kMips}) {
    for (const bool is_float : {false, true}) {
      CAPTURE(static_cast<int>(proc), is_float);
      const Recording r = read(small(proc, is_float).build());
      REQUIRE(r.warnings.empty());
      REQUIRE(r.frame_count() == 3);
      REQUIRE(r.marker_count() == 2);
      CHECK(r.rate_hz == Approx(120.0));
      CHECK(r.names == std::vector<std::string>{"A", "B"});
      CHECK(r.processor == (proc == Proc::kIntel ? "intel" : proc == Proc::kDec ? "dec" : "mips"));
      CHECK(r.point_encoding == (is_float ? "float" : "int16"));
      const float k = is_float ? 1.0F : 0.5F;  // int16 data are multiplied by SCALE
      for (std::size_t f = 0; f < 3; ++f) {
        CHECK(r.state(f, 0) == SampleState::kMeasured);
        CHECK(r.pos(f, 0).x() == static_cast<float>(100 + f) * k);
        CHECK(r.pos(f, 0).y() == -200.0F * k);
        CHECK(r.residual_mm[r.index(f, 0)] == Approx(3 * 0.5));  // low byte x |SCALE|
        CHECK(r.camera_mask[r.index(f, 0)] == 5);
      }
      // Marker B: frame 0 is exact 0 in x but not 0,0,0; residual 0 = filled; frame 1 word 4 < 0.
      CHECK(r.state(0, 1) == SampleState::kFilled);
      CHECK(r.state(1, 1) == SampleState::kMissing);
      CHECK(r.pos(1, 1).norm() == 0.0F);
      CHECK(r.state(2, 1) == SampleState::kFilled);
      CHECK(r.pos(2, 1).z() == 8.0F * k);
    }
  }
}

TEST_CASE("exact 0,0,0 and NaN are missing; zero_is_missing can be turned off") {
  Builder b(Proc::kIntel);
  auto& s = b.spec();
  s.points = 1;
  s.last = 3;
  b.int16("POINT", "USED", {1});
  b.real("POINT", "SCALE", {-0.1F});
  b.int16("POINT", "FRAMES", {3});
  b.point(0.0F, 0.0F, 0.0F, 2.0F);
  b.point(std::numeric_limits<float>::quiet_NaN(), 1.0F, 1.0F, 2.0F);
  b.point(1.0F, 2.0F, 3.0F, std::numeric_limits<float>::quiet_NaN());
  const auto bytes = b.build();
  const Recording r = read(bytes);
  CHECK(r.state(0, 0) == SampleState::kMissing);
  CHECK(r.state(1, 0) == SampleState::kMissing);
  CHECK(r.state(2, 0) == SampleState::kMissing);
  host_sim::io::C3dReadOptions keep_zero;
  keep_zero.zero_is_missing = false;
  const Recording k = read(bytes, keep_zero);
  CHECK(k.state(0, 0) == SampleState::kMeasured);
  CHECK(k.state(1, 0) == SampleState::kMissing);
}

TEST_CASE("analog samples after each frame's points are skipped (int16 and float)") {
  for (const bool is_float : {false, true}) {
    CAPTURE(is_float);
    Builder b(Proc::kIntel);
    auto& s = b.spec();
    s.points = 2;
    s.last = 4;
    s.scale = is_float ? -1.0F : 1.0F;
    s.analog_words = 99;  // wrong on purpose: the ANALOG group decides
    b.int16("POINT", "USED", {2});
    b.real("POINT", "SCALE", {s.scale});
    b.real("POINT", "RATE", {100.0F});
    b.int16("POINT", "FRAMES", {4});
    b.int16("ANALOG", "USED", {3});
    b.real("ANALOG", "RATE", {400.0F});  // 4 samples per frame x 3 channels = 12 words
    for (int f = 0; f < 4; ++f) {
      b.point(static_cast<float>(10 * f + 1), 2.0F, 3.0F, 1.0F);
      b.point(static_cast<float>(10 * f + 5), 6.0F, 7.0F, 1.0F);
      for (int a = 0; a < 12; ++a) {
        b.analog(static_cast<float>(1000 + a));
      }
    }
    const Recording r = read(b.build());
    REQUIRE(r.frame_count() == 4);
    for (std::size_t f = 0; f < 4; ++f) {
      CHECK(r.pos(f, 0).x() == static_cast<float>(10 * f + 1));
      CHECK(r.pos(f, 1).x() == static_cast<float>(10 * f + 5));
      CHECK(r.pos(f, 1).z() == 7.0F);
    }
    CHECK(has_warning(r, "analog"));
  }
}

TEST_CASE("POINT:FRAMES 65535 defers to LONG_FRAMES or the TRIAL fields") {
  const std::size_t n = 70000;
  for (const int variant : {0, 1}) {
    CAPTURE(variant);
    Builder b(Proc::kIntel);
    auto& s = b.spec();
    s.points = 1;
    s.scale = 1.0F;
    s.first = 0xFFFF;
    s.last = 0xFFFF;
    b.int16("POINT", "USED", {1});
    b.real("POINT", "SCALE", {1.0F});
    b.int16("POINT", "FRAMES", {-1});  // 65535 as an int16 word
    const std::uint32_t first = 100000;
    const std::uint32_t last = first + static_cast<std::uint32_t>(n) - 1;
    if (variant == 0) {
      b.real("POINT", "LONG_FRAMES", {static_cast<float>(n)});
    }
    b.int16("TRIAL", "ACTUAL_START_FIELD",
            {static_cast<std::int16_t>(first & 0xFFFF), static_cast<std::int16_t>(first >> 16)});
    b.int16("TRIAL", "ACTUAL_END_FIELD",
            {static_cast<std::int16_t>(last & 0xFFFF), static_cast<std::int16_t>(last >> 16)});
    for (std::size_t f = 0; f < n + 5; ++f) {  // a few spare frames beyond the count
      b.point(static_cast<float>(f % 1000 + 1), 1.0F, 1.0F, 1.0F);
    }
    const Recording r = read(b.build());
    REQUIRE(r.frame_count() == n);
    CHECK(r.first_frame == 100000);
    CHECK(r.pos(n - 1, 0).x() == static_cast<float>((n - 1) % 1000 + 1));
  }
}

TEST_CASE("POINT:FRAMES above 32767 in an int16 word, and as a float") {
  for (const bool as_float : {false, true}) {
    Builder b(Proc::kMips);
    auto& s = b.spec();
    s.points = 1;
    s.scale = 2.0F;
    s.last = 1;  // stale header
    b.int16("POINT", "USED", {1});
    b.real("POINT", "SCALE", {2.0F});
    if (as_float) {
      b.real("POINT", "FRAMES", {40000.0F});
    } else {
      b.int16("POINT", "FRAMES", {static_cast<std::int16_t>(static_cast<std::uint16_t>(40000))});
    }
    for (int f = 0; f < 40000; ++f) {
      b.point(3.0F, 4.0F, 5.0F, 1.0F);
    }
    const Recording r = read(b.build());
    CHECK(r.frame_count() == 40000);
    CHECK(r.pos(39999, 0).z() == 10.0F);
    CHECK(has_warning(r, "header says 1 frames"));
  }
}

TEST_CASE("frame counts the data cannot hold are cut to what is present") {
  Builder b = small(Proc::kIntel, true);
  std::vector<std::uint8_t>& d = b.spec().data;
  REQUIRE(d.size() == 96);
  d.erase(d.end() - 10, d.end());  // last frame incomplete
  const Recording r = read(b.build());
  CHECK(r.frame_count() == 2);
  CHECK(has_warning(r, "file holds 2 frames, 3 declared"));
}

TEST_CASE("POINT:DATA_START 0 falls back to the header") {
  Builder b = small(Proc::kDec, false);
  b.int16("POINT", "DATA_START", {0});
  const Recording r = read(b.build());
  CHECK(r.frame_count() == 3);
  CHECK(r.pos(2, 0).x() == 51.0F);
  CHECK(has_warning(r, "DATA_START is 0"));
}

TEST_CASE("a file with no parameter section is read from the header") {
  Builder b = small(Proc::kIntel, true);
  b.spec().no_parameter_section = true;
  const Recording r = read(b.build());
  REQUIRE(r.marker_count() == 2);
  CHECK(r.frame_count() == 3);
  CHECK(r.names == std::vector<std::string>{"Point1", "Point2"});
  CHECK(r.rate_hz == Approx(120.0));
  CHECK(has_warning(r, "no parameter section"));
}

TEST_CASE("a corrupt record link is stepped over; labels continue in LABELS2") {
  Builder b(Proc::kIntel);
  auto& s = b.spec();
  s.points = 4;
  s.last = 1;
  b.int16("POINT", "USED", {4});
  b.real("POINT", "SCALE", {-1.0F});
  b.int16("POINT", "FRAMES", {1});
  b.text("POINT", "LABELS", {"A", ""});
  b.spec().params.back().use_override = true;
  b.spec().params.back().link_override = 16129;  // sgi_int.c3d's bad link
  b.text("POINT", "LABELS2", {"A", "*7"});
  b.text("POINT", "UNITS", {"m"});
  for (int m = 0; m < 4; ++m) {
    b.point(1.0F, 2.0F, 3.0F, 1.0F);
  }
  const Recording r = read(b.build());
  CHECK(r.names == std::vector<std::string>{"A", "Point2", "A#2", "*7"});
  CHECK(has_warning(r, "links to byte"));
  CHECK(r.units_original == "m");
  CHECK(r.pos(0, 3).z() == 3000.0F);
  CHECK(r.residual_mm[0] == Approx(1000.0));  // 1 x |SCALE| m
}

TEST_CASE("unreadable inputs throw one line naming the file") {
  const auto msg = [](const std::vector<std::uint8_t>& b) {
    try {
      (void)read_c3d_bytes(b.data(), b.size(), "bad.c3d");
    } catch (const host_sim::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(msg({}) == "bad.c3d: empty file");
  CHECK(msg(std::vector<std::uint8_t>(100, 0x50)).rfind("bad.c3d: too short", 0) == 0);
  std::vector<std::uint8_t> csv(600, ',');
  CHECK(msg(csv).rfind("bad.c3d: not a C3D file", 0) == 0);
  CHECK_THROWS_AS(host_sim::io::read_c3d("/nonexistent/x.c3d"), host_sim::Error);
}

TEST_CASE("synthetic round trip: >255 markers use LABELS2, states and values survive") {
  Recording r;
  const std::size_t markers = 300;
  const std::size_t frames = 40;
  for (std::size_t m = 0; m < markers; ++m) {
    r.names.push_back("M" + std::to_string(m));
    r.descriptions.push_back(m % 3 == 0 ? "" : "desc " + std::to_string(m));
  }
  r.names[7] = "*7";
  r.rate_hz = 200.0;
  r.first_frame = 17;
  r.resize(frames, markers);
  for (std::size_t f = 0; f < frames; ++f) {
    for (std::size_t m = 0; m < markers; ++m) {
      const float v = static_cast<float>(f) * 1.37F + static_cast<float>(m) * 0.011F + 0.5F;
      const std::size_t k = (f + m) % 5;
      if (k == 0) {
        continue;  // missing
      }
      const SampleState s = k == 1 ? SampleState::kFilled : SampleState::kMeasured;
      r.set(f, m, Eigen::Vector3f(v, -2.0F * v, 1000.0F + v), s,
            s == SampleState::kMeasured ? 0.05F * static_cast<float>(k) : 0.0F);
      r.camera_mask[r.index(f, m)] = static_cast<std::uint8_t>(m % 128);
    }
  }
  const std::vector<std::uint8_t> bytes = host_sim::io::write_c3d_bytes(r);
  CHECK(bytes.size() % 512 == 0);
  const Recording back = read(bytes);
  CHECK(back.warnings.empty());
  c3d_test::require_round_trip(r, back, bytes);
  CHECK(back.descriptions == r.descriptions);
  CHECK(back.format == "c3d");
  CHECK(back.processor == "intel");
  CHECK(back.point_encoding == "float");
}

TEST_CASE("synthetic round trip: >65535 frames and a first frame beyond 16 bits") {
  Recording r;
  r.names = {"a", "b"};
  r.rate_hz = 200.0;
  r.first_frame = 70000;
  const std::size_t frames = 70001;
  r.resize(frames, 2);
  for (std::size_t f = 0; f < frames; ++f) {
    r.set(f, 0, Eigen::Vector3f(static_cast<float>(f) * 0.01F + 1.0F, 2.0F, 3.0F),
          SampleState::kMeasured, 0.2F);
    if (f % 7 != 0) {
      r.set(f, 1, Eigen::Vector3f(-1.0F, static_cast<float>(f), 5.5F), SampleState::kFilled, 0.0F);
    }
  }
  const std::vector<std::uint8_t> bytes = host_sim::io::write_c3d_bytes(r);
  const Recording back = read(bytes);
  CHECK(back.warnings.empty());
  c3d_test::require_round_trip(r, back, bytes);
}

TEST_CASE("write_c3d writes the same bytes as write_c3d_bytes; read_c3d reads them back") {
  Recording r;
  r.names = {"x"};
  r.rate_hz = 100.0;
  r.resize(70000, 1);  // > 1 MiB of frames: several streaming chunks
  for (std::size_t f = 0; f < r.frame_count(); ++f) {
    r.set(f, 0, Eigen::Vector3f(1.0F, static_cast<float>(f), 3.0F), SampleState::kMeasured, 1.0F);
  }
  const std::string path =
      (std::filesystem::temp_directory_path() / "gapless_test_c3d_write.c3d").string();
  host_sim::io::write_c3d(r, path);
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> file((std::istreambuf_iterator<char>(in)),
                                       std::istreambuf_iterator<char>());
  CHECK(file == host_sim::io::write_c3d_bytes(r));
  const Recording back = host_sim::io::read_c3d(path);
  c3d_test::require_round_trip(r, back, file);
  std::filesystem::remove(path);
  CHECK_THROWS_AS(host_sim::io::write_c3d(r, "/nonexistent/dir/x.c3d"), host_sim::Error);
}

TEST_CASE("hostile counts are bounded by the bytes present") {
  SECTION("65535 points and a huge LONG_FRAMES in a tiny file") {
    Builder b(Proc::kIntel);
    auto& s = b.spec();
    s.points = 0xFFFF;
    s.last = 0xFFFF;
    b.int16("POINT", "USED", {-1});  // 65535
    b.real("POINT", "SCALE", {-1.0F});
    b.int16("POINT", "FRAMES", {-1});
    b.real("POINT", "LONG_FRAMES", {1.0e12F});
    b.point(1.0F, 2.0F, 3.0F, 1.0F);
    const Recording r = read(b.build());
    CHECK(r.marker_count() == 65535);
    CHECK(r.frame_count() == 0);  // not even one frame of 65535 points is present
    CHECK(has_warning(r, "file holds 0 frames"));
  }
  SECTION("data start beyond the end of the file") {
    Builder b = small(Proc::kIntel, true);
    b.int16("POINT", "DATA_START", {30000});
    const Recording r = read(b.build());
    CHECK(r.frame_count() == 0);
    CHECK(has_warning(r, "file holds 0 frames"));
  }
  SECTION("parameter section block beyond the file") {
    Builder b = small(Proc::kIntel, true);
    std::vector<std::uint8_t> bytes = b.build();
    bytes[0] = 200;
    const Recording r = read(bytes);
    CHECK(has_warning(r, "outside the file"));
    CHECK(r.marker_count() == 2);  // header-only
  }
  SECTION("a parameter whose dimensions claim more than the section") {
    Builder b = small(Proc::kIntel, true);
    c3d_test::Param p{"POINT", "HUGE", 4, {255, 255, 255}, {1, 2, 3, 4}, 0, false};
    b.spec().params.insert(b.spec().params.begin(), p);
    const Recording r = read(b.build());
    CHECK(has_warning(r, "HUGE"));
    // Its link is intact, so the parameters after it are still read.
    CHECK(r.names == std::vector<std::string>{"A", "B"});
    CHECK(r.frame_count() == 3);
  }
}
