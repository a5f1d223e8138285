#include "core/source_id_labeler.hpp"

namespace core {

Status SourceIdLabeler::configure(std::size_t marker_count) noexcept {
  if (marker_count == 0 || marker_count > kMaxMarkers) {
    return Status::kInvalidArgument;
  }
  marker_count_ = marker_count;
  slots_used_ = 0;
  slot_ids_.fill(0);
  return Status::kOk;
}

void SourceIdLabeler::step(const PointFrame& in, MarkerFrame& out) noexcept {
  out.frame_number = in.frame_number;
  out.stamp_us = in.stamp_us;
  out.counters = FrameCounters{};
  // marker_count_ <= kMaxMarkers, so resize cannot fail.
  (void)out.markers.resize(marker_count_);
  for (MarkerSample& m : out.markers) {
    m = MarkerSample{};
  }
  for (const Point& p : in.points) {
    if (p.source_id == 0) {
      ++out.counters.unassigned_points;
      continue;
    }
    std::size_t slot = slots_used_;
    for (std::size_t s = 0; s < slots_used_; ++s) {
      if (slot_ids_[s] == p.source_id) {
        slot = s;
        break;
      }
    }
    if (slot == slots_used_) {
      if (slots_used_ == marker_count_) {
        ++out.counters.unassigned_points;
        continue;
      }
      slot_ids_[slots_used_++] = p.source_id;
      ++out.counters.new_tracks;
    }
    MarkerSample& m = out.markers[slot];
    m.pos_mm = p.pos_mm;
    m.state = MarkerState::kMeasured;
    m.expected_error_mm = p.residual_mm > 0.0F ? p.residual_mm : 0.0F;
  }
  out.health = summarize_health(out, 0.25F);
}

}  // namespace core
