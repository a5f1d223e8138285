#include "core/types.hpp"

namespace core {

const char* to_string(MarkerState s) noexcept {
  switch (s) {
    case MarkerState::kMissing:
      return "missing";
    case MarkerState::kMeasured:
      return "measured";
    case MarkerState::kPredicted:
      return "predicted";
    case MarkerState::kBlended:
      return "blended";
    case MarkerState::kInterpolated:
      return "interpolated";
  }
  return "unknown";
}

const char* to_string(Health h) noexcept {
  switch (h) {
    case Health::kAllMeasured:
      return "all_measured";
    case Health::kSomePredicted:
      return "some_predicted";
    case Health::kDegraded:
      return "degraded";
    case Health::kLost:
      return "lost";
  }
  return "unknown";
}

Health summarize_health(const MarkerFrame& frame, float degraded_share) noexcept {
  std::size_t measured = 0;
  for (const MarkerSample& m : frame.markers) {
    if (m.state == MarkerState::kMeasured) {
      ++measured;
    }
  }
  const std::size_t n = frame.markers.size();
  if (n == 0 || measured == 0) {
    return Health::kLost;
  }
  if (measured == n) {
    return Health::kAllMeasured;
  }
  const float not_measured = static_cast<float>(n - measured) / static_cast<float>(n);
  return not_measured >= degraded_share ? Health::kDegraded : Health::kSomePredicted;
}

}  // namespace core
