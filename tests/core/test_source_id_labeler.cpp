#include <catch2/catch.hpp>

#include "alloc_counter.hpp"
#include "core/source_id_labeler.hpp"

using core::MarkerState;
using core::Status;

namespace {
core::Point pt(float x, std::uint32_t id) {
  core::Point p;
  p.pos_mm = core::Vec3f(x, 0.0F, 0.0F);
  p.source_id = id;
  return p;
}
}  // namespace

TEST_CASE("source-id labeler assigns slots by first appearance and reports missing") {
  core::SourceIdLabeler l;
  CHECK(l.configure(0) == Status::kInvalidArgument);
  CHECK(l.configure(core::kMaxMarkers + 1) == Status::kInvalidArgument);
  REQUIRE(l.configure(2) == Status::kOk);
  static core::PointFrame in;
  static core::MarkerFrame out;
  in.frame_number = 7;
  REQUIRE(in.points.push_back(pt(1, 50)) == Status::kOk);
  REQUIRE(in.points.push_back(pt(2, 0)) == Status::kOk);  // no id
  l.step(in, out);
  CHECK(out.frame_number == 7);
  REQUIRE(out.markers.size() == 2);
  CHECK(out.markers[0].state == MarkerState::kMeasured);
  CHECK(out.markers[0].pos_mm.x() == 1.0F);
  CHECK(out.markers[1].state == MarkerState::kMissing);
  CHECK(out.counters.unassigned_points == 1);
  CHECK(out.counters.new_tracks == 1);

  in.points.clear();
  REQUIRE(in.points.push_back(pt(3, 60)) == Status::kOk);
  REQUIRE(in.points.push_back(pt(4, 70)) == Status::kOk);  // third id, only two slots
  alloc_counter::arm();
  l.step(in, out);
  CHECK(alloc_counter::disarm() == 0);
  CHECK(out.markers[0].state == MarkerState::kMissing);
  CHECK(out.markers[1].state == MarkerState::kMeasured);
  CHECK(out.markers[1].pos_mm.x() == 3.0F);
  CHECK(out.counters.unassigned_points == 1);
  CHECK(l.slots_used() == 2);
}
