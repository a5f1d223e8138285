#include <catch2/catch.hpp>

#include "host_sim/recording.hpp"
#include "host_sim/synthetic_arm.hpp"

using host_sim::Recording;
using host_sim::SampleState;

TEST_CASE("recording stores samples frame-major and resets missing ones") {
  Recording r;
  r.names = {"A", "B"};
  r.resize(3, 2);
  CHECK(r.frame_count() == 3);
  CHECK(r.marker_count() == 2);
  CHECK_FALSE(r.has(0, 0));
  r.set(1, 1, Eigen::Vector3f(1, 2, 3), SampleState::kMeasured, 0.4F);
  CHECK(r.has(1, 1));
  CHECK(r.pos(1, 1).y() == 2.0F);
  CHECK(r.xyz_mm[3 * (1 * 2 + 1) + 2] == 3.0F);
  CHECK(r.residual_mm[r.index(1, 1)] == Approx(0.4F));
  r.set_missing(1, 1);
  CHECK_FALSE(r.has(1, 1));
  CHECK(r.pos(1, 1).norm() == 0.0F);
  CHECK(r.find("B") == 1);
  CHECK(r.find("C") == -1);
}

TEST_CASE("gap statistics count runs, including leading and trailing ones") {
  Recording r;
  r.names = {"A", "B"};
  r.resize(10, 2);
  for (std::size_t f : {2u, 3u, 4u, 7u}) {
    r.set(f, 0, Eigen::Vector3f::Ones(), SampleState::kMeasured);
  }
  const auto g = host_sim::gap_stats(r, 0);
  CHECK(g.missing == 6);
  CHECK(g.gaps == 3);  // 0-1, 5-6, 8-9
  CHECK(g.longest_gap == 2);
  CHECK_FALSE(g.never_visible);
  CHECK(host_sim::gap_stats(r, 1).never_visible);
  CHECK(host_sim::gap_stats(r).missing == 16);
}

TEST_CASE("unit conversion factors") {
  CHECK(host_sim::mm_per_unit("mm") == 1.0);
  CHECK(host_sim::mm_per_unit("M") == 1000.0);
  CHECK(host_sim::mm_per_unit(" cm ") == 10.0);
  CHECK(host_sim::mm_per_unit("furlong") == 0.0);
}

TEST_CASE("synthetic arm keeps the study's elbow-wrist distances") {
  host_sim::SyntheticArmOptions o;
  o.seconds = 2.0;
  o.noise_mm = 0.0;
  const Recording r = host_sim::make_synthetic_arm(o);
  REQUIRE(r.frame_count() == 400);
  REQUIRE(r.marker_count() == 6);
  for (std::size_t f = 0; f < r.frame_count(); f += 37) {
    CHECK((r.pos(f, 0) - r.pos(f, 1)).norm() == Approx(144.0).margin(0.5));  // S-UA
    CHECK((r.pos(f, 1) - r.pos(f, 2)).norm() == Approx(222.3).margin(0.5));  // UA-E
    CHECK((r.pos(f, 2) - r.pos(f, 3)).norm() == Approx(243.0).margin(0.5));  // E-IW
    CHECK((r.pos(f, 2) - r.pos(f, 4)).norm() == Approx(232.6).margin(0.5));  // E-TW
    CHECK((r.pos(f, 2) - r.pos(f, 5)).norm() == Approx(225.9).margin(0.5));  // E-OW
    CHECK((r.pos(f, 3) - r.pos(f, 4)).norm() == Approx(58.3).margin(2.5));   // IW-TW
    CHECK((r.pos(f, 3) - r.pos(f, 5)).norm() == Approx(86.8).margin(2.5));   // IW-OW
    CHECK((r.pos(f, 4) - r.pos(f, 5)).norm() == Approx(59.1).margin(2.5));   // TW-OW
  }
}
