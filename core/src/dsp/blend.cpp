// The study's reappearance blend (see core/include/core/dsp/blend.hpp).
#include "core/dsp/blend.hpp"

namespace core::dsp {

Status ReappearanceBlend::configure(int n_frames) noexcept {
  if (n_frames < 1 || n_frames > kMaxBlendFrames) {
    return Status::kInvalidArgument;
  }
  n_ = n_frames;
  active_ = false;
  i_ = 0;
  return Status::kOk;
}

void ReappearanceBlend::start(const Vec3f& predicted_mm) noexcept {
  prev_mm_ = predicted_mm;
  i_ = 0;
  active_ = true;
}

Vec3f ReappearanceBlend::step(const Vec3f& data_mm) noexcept {
  if (!active_) {
    prev_mm_ = data_mm;
    return data_mm;
  }
  ++i_;
  // Step 1 moves 1/n from the prediction, step i moves i/n from the previous output; both are
  // "previous value + (i/n) (data - previous value)".
  const float w = static_cast<float>(i_) / static_cast<float>(n_);
  const Vec3f out = i_ >= n_ ? data_mm : Vec3f(prev_mm_ + w * (data_mm - prev_mm_));
  prev_mm_ = out;
  if (i_ >= n_) {
    active_ = false;
  }
  return out;
}

}  // namespace core::dsp
