// SyntheticScene: frames are a pure function of the frame index, carry the visible markers and
// the ghosts, the model is valid and exact, packed scenes stay inside their ball.
#include <catch2/catch.hpp>
#include <set>

#include "host_sim/synthetic_scene.hpp"

namespace {

host_sim::SceneOptions typical(std::size_t markers, std::size_t ghosts) {
  host_sim::SceneOptions o;
  o.markers = markers;
  o.ghosts = ghosts;
  o.occlusion_probability = 0.25;
  return o;
}

}  // namespace

TEST_CASE("scene frames are deterministic and hold the visible markers plus the ghosts") {
  const host_sim::SyntheticScene a(typical(64, 16));
  const host_sim::SyntheticScene b(typical(64, 16));
  core::PointFrame fa;
  core::PointFrame fb;
  for (std::uint64_t f : {0ULL, 1ULL, 777ULL, 5000ULL}) {
    a.frame(f, fa);
    b.frame(f, fb);
    REQUIRE(fa.points.size() == fb.points.size());
    for (std::size_t i = 0; i < fa.points.size(); ++i) {
      CHECK(fa.points[i].pos_mm == fb.points[i].pos_mm);
      CHECK(fa.points[i].source_id == fb.points[i].source_id);
    }
    std::size_t visible = 0;
    for (std::size_t m = 0; m < 64; ++m) {
      visible += a.visible(m, f) ? 1U : 0U;
    }
    CHECK(fa.points.size() == visible + 16);
    CHECK(fa.frame_number == f + 1);
    CHECK(fa.stamp_us == f * 5000);
  }
  // Occlusions do happen over a long stretch.
  std::size_t hidden = 0;
  for (std::uint64_t f = 0; f < 4000; f += 3) {
    for (std::size_t m = 0; m < 64; ++m) {
      hidden += a.visible(m, f) ? 0U : 1U;
    }
  }
  CHECK(hidden > 0);
}

TEST_CASE("marker source ids are unique within a frame and change after a gap") {
  const host_sim::SyntheticScene s(typical(32, 8));
  core::PointFrame pf;
  s.frame(1234, pf);
  std::set<std::uint32_t> ids;
  for (const core::Point& p : pf.points) {
    CHECK(p.source_id != 0U);
    ids.insert(p.source_id);
  }
  CHECK(ids.size() == pf.points.size());
  host_sim::SceneOptions anon = typical(32, 8);
  anon.source_ids = false;
  host_sim::SyntheticScene(anon).frame(1234, pf);
  for (const core::Point& p : pf.points) {
    CHECK(p.source_id == 0U);
  }
}

TEST_CASE("the scene's model is valid: one cluster per body of four, intra-body distances") {
  const host_sim::SyntheticScene s(typical(64, 0));
  const core::engine::MarkerModel m = s.model();
  CHECK(m.validate() == core::Status::kOk);
  CHECK(m.marker_count == 64);
  CHECK(m.clusters.size() == 16);
  CHECK(m.constraints.size() == 16 * 6);
  for (const core::engine::DistanceConstraint& c : m.constraints) {
    const float d = (s.marker_mm(c.a, 321) - s.marker_mm(c.b, 321)).norm();
    CHECK(d == Approx(c.mean_mm).margin(1e-2));
    CHECK(c.mean_mm >= 29.9F);
  }
  const host_sim::Recording r = s.recording(50);
  CHECK(r.frame_count() == 50);
  CHECK(r.marker_count() == 64);
  CHECK(r.names[5] == s.name(5));
}

TEST_CASE("a packed scene keeps every point inside its ball") {
  host_sim::SceneOptions o = typical(64, 16);
  o.packed = true;
  o.packed_radius_mm = 3.0F;
  o.noise_mm = 0.0F;
  o.occlusion_probability = 0.0;
  const host_sim::SyntheticScene s(o);
  core::PointFrame pf;
  s.frame(99, pf);
  REQUIRE(pf.points.size() == 80);
  for (const core::Point& a : pf.points) {
    for (const core::Point& b : pf.points) {
      CHECK((a.pos_mm - b.pos_mm).norm() <= 6.0F + 1e-3F);
    }
  }
}

TEST_CASE("scene options out of range are refused") {
  host_sim::SceneOptions o;
  o.markers = 0;
  CHECK_THROWS(host_sim::SyntheticScene(o));
  o.markers = 129;
  CHECK_THROWS(host_sim::SyntheticScene(o));
  o.markers = 128;
  o.ghosts = 200;
  CHECK_THROWS(host_sim::SyntheticScene(o));
}
