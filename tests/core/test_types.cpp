#include <catch2/catch.hpp>
#include <cstring>

#include "core/status.hpp"
#include "core/types.hpp"

using core::Health;
using core::MarkerFrame;
using core::MarkerSample;
using core::MarkerState;

namespace {
MarkerFrame frame_with(std::initializer_list<MarkerState> states) {
  MarkerFrame f;
  for (MarkerState s : states) {
    MarkerSample m;
    m.state = s;
    REQUIRE(f.markers.push_back(m) == core::Status::kOk);
  }
  return f;
}
}  // namespace

TEST_CASE("health summary from marker states") {
  CHECK(core::summarize_health(frame_with({}), 0.25F) == Health::kLost);
  CHECK(core::summarize_health(frame_with({MarkerState::kMeasured, MarkerState::kMeasured}),
                               0.25F) == Health::kAllMeasured);
  CHECK(core::summarize_health(
            frame_with({MarkerState::kMeasured, MarkerState::kMeasured, MarkerState::kMeasured,
                        MarkerState::kMeasured, MarkerState::kMeasured, MarkerState::kPredicted}),
            0.25F) == Health::kSomePredicted);
  CHECK(core::summarize_health(frame_with({MarkerState::kMeasured, MarkerState::kPredicted}),
                               0.25F) == Health::kDegraded);
  CHECK(core::summarize_health(frame_with({MarkerState::kMissing, MarkerState::kPredicted}),
                               0.25F) == Health::kLost);
}

TEST_CASE("names of states and statuses are stable") {
  CHECK(std::strcmp(core::to_string(MarkerState::kBlended), "blended") == 0);
  CHECK(std::strcmp(core::to_string(MarkerState::kInterpolated), "interpolated") == 0);
  CHECK(std::strcmp(core::to_string(Health::kSomePredicted), "some_predicted") == 0);
  CHECK(std::strcmp(core::to_string(core::Status::kBadChecksum), "bad_checksum") == 0);
  CHECK(std::strcmp(core::to_string(core::Status::kOk), "ok") == 0);
  CHECK(core::has_position(MarkerState::kPredicted));
  CHECK_FALSE(core::has_position(MarkerState::kMissing));
}

TEST_CASE("point frame capacity is kMaxPoints; overflow is reported") {
  static core::PointFrame f;
  for (std::size_t i = 0; i < core::kMaxPoints; ++i) {
    REQUIRE(f.points.push_back(core::Point{}) == core::Status::kOk);
  }
  CHECK(f.points.push_back(core::Point{}) == core::Status::kFull);
  CHECK(f.points.size() == 256);
}
