// SourceIdProcessor: the FrameProcessor gaplessd runs when its config names no model:
// core::SourceIdLabeler (trust the capture system's ids; slot k = the k-th source id seen). With
// a model, main builds an EngineProcessor instead (make_processor() in firmware/main.cpp).
// Callers: gaplessd's main, daemon tests. Cost: the labeler's, O(points x markers), no heap.
#pragma once

#include <cstddef>

#include "core/source_id_labeler.hpp"
#include "firmware/loop.hpp"

namespace firmware {

class SourceIdProcessor final : public FrameProcessor {
 public:
  /// kInvalidArgument when marker_count is 0 or above core::kMaxMarkers.
  [[nodiscard]] core::Status configure(std::size_t marker_count) noexcept {
    return labeler_.configure(marker_count);
  }
  bool process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
    labeler_.step(in, out);
    return true;
  }

 private:
  core::SourceIdLabeler labeler_;
};

}  // namespace firmware
