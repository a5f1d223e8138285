#include "core/engine/lagged_engine.hpp"

namespace core::engine {

Status LaggedEngine::configure(const MarkerModel& model, const EngineConfig& config,
                               int lag_frames) noexcept {
  if (lag_frames < 0 || lag_frames > kMaxLagFrames) {
    return Status::kInvalidArgument;
  }
  const Status s = engine_.configure(model, config);
  if (s != Status::kOk) {
    return s;
  }
  lag_ = lag_frames;
  reset();
  return Status::kOk;
}

void LaggedEngine::reset() noexcept {
  engine_.reset();
  head_ = kSlots - 1;
  count_ = 0;
  emitted_points_.fill(-1);
  skip_blend_.fill(0);
}

bool LaggedEngine::step(const PointFrame& in, MarkerFrame& out) noexcept {
  head_ = (head_ + 1) % kSlots;
  MarkerFrame& cur = ring_[head_];
  engine_.step(in, cur);
  const std::size_t n = engine_.marker_count();
  for (std::size_t m = 0; m < n; ++m) {
    points_[head_][m] = static_cast<std::int16_t>(engine_.assigned_point(m));
  }
  count_ = count_ < kSlots ? count_ + 1 : kSlots;
  if (lag_ > 0) {
    close_gaps(head_);
  }
  if (static_cast<int>(count_) > lag_) {
    emit(out);
    return true;
  }
  return false;
}

bool LaggedEngine::flush(MarkerFrame& out) noexcept {
  if (count_ == 0) {
    return false;
  }
  emit(out);
  return true;
}

void LaggedEngine::emit(MarkerFrame& out) noexcept {
  const std::size_t slot = slot_back(count_ - 1);
  out = ring_[slot];
  for (std::size_t m = 0; m < engine_.marker_count(); ++m) {
    emitted_points_[m] = points_[slot][m];
  }
  --count_;
}

void LaggedEngine::close_gaps(std::size_t slot) noexcept {
  MarkerFrame& cur = ring_[slot];
  const std::size_t n = engine_.marker_count();
  for (std::size_t m = 0; m < n; ++m) {
    MarkerSample& s = cur.markers[m];
    if (engine_.assigned_point(m) < 0) {
      skip_blend_[m] = 0;
      continue;
    }
    const int g = engine_.gap_before(m);
    if (g == 0) {
      if (skip_blend_[m] != 0 && s.state == MarkerState::kBlended) {
        s.pos_mm = engine_.config().smooth_output ? s.pos_mm : engine_.measured_mm(m);
        s.state = MarkerState::kMeasured;
      } else {
        skip_blend_[m] = 0;
      }
      continue;
    }
    skip_blend_[m] = 0;
    // The gap's frames must all still be held (not emitted) and be consecutive.
    const auto gu = static_cast<std::size_t>(g);
    if (g > lag_ || gu + 1 > count_ || gu + 1 > kSlots - 1) {
      continue;
    }
    bool consecutive = true;
    for (std::size_t k = 1; k <= gu; ++k) {
      const MarkerFrame& f = ring_[slot_back(k)];
      const MarkerFrame& next = ring_[slot_back(k - 1)];
      consecutive = consecutive && f.frame_number + 1 == next.frame_number;
    }
    if (!consecutive) {
      continue;
    }
    const Vec3f data = engine_.measured_mm(m);
    // Anchor before the gap: a measured sample still in the ring, if any.
    const bool have_before = gu + 2 <= count_ &&
                             has_position(ring_[slot_back(gu + 1)].markers[m].state) &&
                             ring_[slot_back(gu + 1)].markers[m].state != MarkerState::kPredicted;
    const Vec3f before = have_before ? ring_[slot_back(gu + 1)].markers[m].pos_mm : data;
    const Vec3f err =
        engine_.has_prediction(m) ? Vec3f(data - engine_.predicted_mm(m)) : Vec3f::Zero();
    for (std::size_t k = 1; k <= gu; ++k) {
      // k frames back from the reappearance: position j = g + 1 - k in the gap (1-based).
      MarkerSample& gs = ring_[slot_back(k)].markers[m];
      const float w = static_cast<float>(gu + 1 - k) / static_cast<float>(gu + 1);
      if (gs.state == MarkerState::kPredicted && engine_.has_prediction(m)) {
        gs.pos_mm += w * err;
      } else if (have_before) {
        gs.pos_mm = before + w * (data - before);
      } else {
        continue;
      }
      gs.state = MarkerState::kInterpolated;
    }
    if (s.state == MarkerState::kBlended) {
      s.pos_mm = engine_.config().smooth_output ? s.pos_mm : data;
      s.state = MarkerState::kMeasured;
    }
    skip_blend_[m] = 1;
  }
}

}  // namespace core::engine
