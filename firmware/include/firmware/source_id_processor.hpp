// SourceIdProcessor: the FrameProcessor gaplessd runs until the model-based engine is wired in:
// core::SourceIdLabeler (trust the capture system's ids). This is the seam to swap: main builds
// one FrameProcessor in make_processor() (firmware/main.cpp) and hands it to the loop.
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
  void process(const core::PointFrame& in, core::MarkerFrame& out) noexcept override {
    labeler_.step(in, out);
  }

 private:
  core::SourceIdLabeler labeler_;
};

}  // namespace firmware
