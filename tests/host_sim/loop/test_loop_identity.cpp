// The simulated box equals the engine run directly, on the synthetic arm with the default faults
// (occlusions, anonymous reappearances, ghosts, swaps, dropped frames): lag 0 (what `gapless
// sim` scores and `gapless demo` shows) and a lag of 6 frames, bit for bit.
#include <catch2/catch.hpp>

#include "host_sim/engine/model_io.hpp"
#include "host_sim/synthetic_arm.hpp"
#include "identity.hpp"

using namespace host_sim;

TEST_CASE("loop over the simulated HAL = engine stepped directly (synthetic arm, faults)") {
  SyntheticArmOptions o;
  o.seconds = 8.0;
  o.seed = 3;
  const Recording all = make_synthetic_arm(o);
  engine::LearnOptions lo;
  lo.last_frame = 600;  // the first 3 s
  const core::engine::MarkerModel model = engine::learn_model(all, lo);
  const std::vector<int> idx = engine::match_columns(all, model);
  const engine::SimInput input = engine::inject_faults(all, idx, engine::FaultProfile{}, 21);
  REQUIRE(input.dropped_frames > 0);  // the frame-number gaps the loop must count, not bridge
  REQUIRE(input.ghost_points > 0);
  core::engine::EngineConfig cfg;
  cfg.rate_hz = static_cast<float>(all.rate_hz);
  CHECK(identity::require_identical(model, cfg, 0, input) > 1000);
  CHECK(identity::require_identical(model, cfg, 6, input) > 1000);
}
