// Zero allocations after arm: 10000 engine steps with occlusions, ghosts, swaps and a total
// loss, through the lagged engine (lag 10) so the ring and interpolation run too.
#include <catch2/catch.hpp>
#include <memory>

#include "alloc_counter.hpp"
#include "core/engine/lagged_engine.hpp"
#include "engine_fixtures.hpp"

using namespace engine_test;

TEST_CASE("engine step never allocates after configure", "[engine][alloc]") {
  Scene s;
  s.marker_count = 12;
  for (int b = 0; b < 3; ++b) {
    Body body;
    body.markers = {4 * b, 4 * b + 1, 4 * b + 2, 4 * b + 3};
    body.local = irregular_layout(4, 60.0F, static_cast<std::uint32_t>(b + 1));
    body.origin = Vec3f(300.0F * static_cast<float>(b), 0, 1000);
    body.vel_mm_per_frame = Vec3f(0.2F, -0.1F * static_cast<float>(b), 0.05F);
    body.spin_rad_per_frame = 0.002F * static_cast<float>(b + 1);
    s.bodies.push_back(body);
  }
  const core::engine::MarkerModel model = model_of(s, true, true);
  auto le = std::make_unique<core::engine::LaggedEngine>();
  core::engine::EngineConfig cfg;
  REQUIRE(le->configure(model, cfg, 10) == core::Status::kOk);
  FrameBuilder fb(12);
  // Frames are prepared before arming (the test's own vectors allocate).
  std::vector<core::PointFrame> frames;
  frames.reserve(10000);
  for (int f = 0; f < 10000; ++f) {
    for (std::size_t m = 0; m < 12; ++m) {
      fb.hidden[m] = ((f / 37 + static_cast<int>(m) * 5) % 11) == 0;
    }
    fb.ghosts.clear();
    if (f % 13 < 3) {
      fb.ghosts.push_back(Vec3f(100.0F, 50.0F * static_cast<float>(f % 7), 900.0F));
    }
    if (f % 500 == 250) {
      std::swap(fb.ids[0], fb.ids[5]);
    }
    core::PointFrame pf = fb.build(s.positions(f % 2000), static_cast<std::uint64_t>(f + 1));
    if (f >= 6000 && f < 6100) {
      pf.points.clear();  // total loss: scratch identification afterwards
    }
    frames.push_back(pf);
  }
  auto out = std::make_unique<core::MarkerFrame>();
  std::uint64_t emitted = 0;
  alloc_counter::arm();
  for (const core::PointFrame& pf : frames) {
    emitted += le->step(pf, *out) ? 1U : 0U;
  }
  const std::uint64_t allocs = alloc_counter::disarm();
  CHECK(allocs == 0);
  CHECK(emitted == 10000 - 10);
}
