#include "core/engine/marker_model.hpp"

#include <array>
#include <cmath>
#include <cstring>

namespace core::engine {

Status MarkerModel::add_marker(const char* name) noexcept {
  if (marker_count >= kMaxMarkers || name == nullptr) {
    return marker_count >= kMaxMarkers ? Status::kFull : Status::kInvalidArgument;
  }
  MarkerName& n = names[marker_count];
  n.text.fill('\0');
  for (std::size_t i = 0; i < kMaxNameLength && name[i] != '\0'; ++i) {
    n.text[i] = name[i];
  }
  ++marker_count;
  return Status::kOk;
}

Status MarkerModel::add_cluster(const MarkerIndex* members, const Vec3f* layout_mm,
                                std::size_t n) noexcept {
  if (members == nullptr || layout_mm == nullptr || n < 3 || n > kMaxClusterMembers) {
    return Status::kInvalidArgument;
  }
  if (clusters.full()) {
    return Status::kFull;
  }
  Vec3f centroid = Vec3f::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (members[i] >= marker_count || cluster_of(members[i]) >= 0 || !layout_mm[i].allFinite()) {
      return Status::kInvalidArgument;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (members[j] == members[i]) {
        return Status::kInvalidArgument;
      }
    }
    centroid += layout_mm[i];
  }
  centroid /= static_cast<float>(n);
  Cluster c;
  for (std::size_t i = 0; i < n; ++i) {
    (void)c.members.push_back(members[i]);
    c.layout_mm[i] = layout_mm[i] - centroid;
  }
  return clusters.push_back(c);
}

namespace {

bool constraint_ok(const DistanceConstraint& c, std::size_t marker_count) noexcept {
  if (c.a >= marker_count || c.b >= marker_count || c.a == c.b || !(c.mean_mm > 0.0F) ||
      !(c.std_mm > 0.0F) || !std::isfinite(c.mean_mm) || !std::isfinite(c.std_mm)) {
    return false;
  }
  if (c.lo_mm == 0.0F && c.hi_mm == 0.0F) {
    return true;  // no range
  }
  return c.lo_mm >= 0.0F && c.lo_mm <= c.mean_mm && c.mean_mm <= c.hi_mm && std::isfinite(c.hi_mm);
}

}  // namespace

Status MarkerModel::add_constraint(MarkerIndex a, MarkerIndex b, float mean_mm, float std_mm,
                                   float lo_mm, float hi_mm) noexcept {
  DistanceConstraint c;
  c.a = a;
  c.b = b;
  c.mean_mm = mean_mm;
  c.std_mm = std_mm;
  c.lo_mm = lo_mm;
  c.hi_mm = hi_mm;
  if (!constraint_ok(c, marker_count)) {
    return Status::kInvalidArgument;
  }
  return constraints.push_back(c);
}

namespace {

bool chirality_ok(const Chirality& c, std::size_t marker_count) noexcept {
  const std::array<MarkerIndex, 4> q{c.a, c.b, c.c, c.d};
  for (std::size_t i = 0; i < 4; ++i) {
    if (q[i] >= marker_count) {
      return false;
    }
    for (std::size_t j = i + 1; j < 4; ++j) {
      if (q[i] == q[j]) {
        return false;
      }
    }
  }
  return c.min_abs > 0.0F && c.min_abs <= 1.0F && (c.sign == 1 || c.sign == -1);
}

}  // namespace

Status MarkerModel::add_chirality(const Chirality& c) noexcept {
  if (!chirality_ok(c, marker_count)) {
    return Status::kInvalidArgument;
  }
  return chiralities.push_back(c);
}

Status MarkerModel::validate() const noexcept {
  if (marker_count == 0 || marker_count > kMaxMarkers || !(noise_mm > 0.0F) ||
      !std::isfinite(noise_mm)) {
    return Status::kInvalidArgument;
  }
  std::array<bool, kMaxMarkers> in_cluster{};
  for (const Cluster& c : clusters) {
    if (c.members.size() < 3) {
      return Status::kInvalidArgument;
    }
    for (std::size_t i = 0; i < c.members.size(); ++i) {
      const MarkerIndex m = c.members[i];
      if (m >= marker_count || in_cluster[m] || !c.layout_mm[i].allFinite()) {
        return Status::kInvalidArgument;
      }
      in_cluster[m] = true;
    }
  }
  for (const DistanceConstraint& c : constraints) {
    if (!constraint_ok(c, marker_count)) {
      return Status::kInvalidArgument;
    }
  }
  for (const Chirality& c : chiralities) {
    if (!chirality_ok(c, marker_count)) {
      return Status::kInvalidArgument;
    }
  }
  return Status::kOk;
}

int MarkerModel::find(const char* name) const noexcept {
  if (name == nullptr) {
    return -1;
  }
  for (std::size_t i = 0; i < marker_count; ++i) {
    if (std::strncmp(names[i].text.data(), name, kMaxNameLength + 1) == 0) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

int MarkerModel::cluster_of(std::size_t marker) const noexcept {
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    for (const MarkerIndex m : clusters[c].members) {
      if (m == marker) {
        return static_cast<int>(c);
      }
    }
  }
  return -1;
}

}  // namespace core::engine
