#include "firmware/engine_processor.hpp"

namespace firmware {

core::Status EngineProcessor::configure(const core::engine::MarkerModel& model,
                                        const core::engine::EngineConfig& config,
                                        int lag_frames) noexcept {
  return engine_.configure(model, config, lag_frames);
}

bool EngineProcessor::process(const core::PointFrame& in, core::MarkerFrame& out) noexcept {
  return engine_.step(in, out);
}

bool EngineProcessor::flush(core::MarkerFrame& out) noexcept {
  return engine_.flush(out);
}

void EngineProcessor::reset() noexcept {
  engine_.reset();
}

}  // namespace firmware
