// The simulated box equals the engine run directly on a real labeled walk (OpenSim's
// subject01_walk.trc, 41 markers at 60 Hz) with injected faults: lag 0 and lag 5, bit for bit.
#include <catch2/catch.hpp>

#include "data_dir.hpp"
#include "host_sim/engine/model_io.hpp"
#include "host_sim/io/recording_io.hpp"
#include "identity.hpp"

using namespace host_sim;

TEST_CASE("loop over the simulated HAL = engine stepped directly (real walk, faults)") {
  const Recording rec = io::read_recording(test_support::data_path(
      "opensim-org+opensim-models/Pipelines/Gait10dof18musc/ExperimentalData/subject01_walk.trc"));
  REQUIRE(rec.frame_count() > 100);
  const core::engine::MarkerModel model = engine::learn_model(rec);
  const std::vector<int> idx = engine::match_columns(rec, model);
  engine::FaultProfile faults;
  faults.drop_frame_probability = 0.03;
  faults.ghost_rate_per_s = 10.0;
  faults.occlusion_rate_per_s = 0.5;
  const engine::SimInput input = engine::inject_faults(rec, idx, faults, 5);
  core::engine::EngineConfig cfg;
  cfg.rate_hz = static_cast<float>(rec.rate_hz);
  CHECK(identity::require_identical(model, cfg, 0, input) > 1000);
  CHECK(identity::require_identical(model, cfg, 5, input) > 1000);
}
