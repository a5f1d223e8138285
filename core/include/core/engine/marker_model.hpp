// MarkerModel: what the engine knows about the marker set before it sees a frame: names, rigid
// clusters (>= 3 markers on one segment with a reference layout), pairwise distance constraints
// (mean, std, learned range), chiralities (the handedness of four markers) and the measurement
// noise level. Learned on the host (`gapless model`), stored as TOML (docs/MODEL_FORMAT.md),
// copied into the engine at configure time.
// Callers: core::engine::Engine, host_sim model learning / TOML I/O, tests.
// Cost: fixed capacity, no heap; add_* are O(1), validate() O(size of the model).
// Units: mm.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>

#include "core/fixed_vector.hpp"
#include "core/limits.hpp"
#include "core/status.hpp"
#include "core/types.hpp"

namespace core::engine {

/// Rigid clusters per model; a marker belongs to at most one cluster.
inline constexpr std::size_t kMaxClusters = 32;
/// Members of one cluster (a body segment rarely carries more).
inline constexpr std::size_t kMaxClusterMembers = 12;
/// Pairwise distance constraints per model.
inline constexpr std::size_t kMaxConstraints = 1024;
/// Constraints kept per marker in the engine's adjacency (the tightest ones win).
inline constexpr std::size_t kMaxNeighbors = 16;
/// Marker index type inside the model (kMaxMarkers = 128 fits).
using MarkerIndex = std::uint8_t;
inline constexpr MarkerIndex kNoMarker = 0xFF;

struct MarkerName {
  std::array<char, kMaxNameLength + 1> text{};
};

struct Cluster {
  FixedVector<MarkerIndex, kMaxClusterMembers> members;
  /// Reference layout in the cluster's own frame (centroid at the origin), one per member.
  std::array<Vec3f, kMaxClusterMembers> layout_mm{};
};

struct DistanceConstraint {
  MarkerIndex a = 0;
  MarkerIndex b = 0;
  float mean_mm = 0.0F;
  float std_mm = 0.0F;
  /// The range the distance kept in the trial learned from, its tails left out (model
  /// learning: the 0.5th and 99.5th percentiles); 0 and 0 when unknown. A distance with a
  /// heavy tail (a hand marker at a racquet's impact, a foot at the edge of a sprint's
  /// capture) is tolerated out to the range on that side, not only to a multiple of std.
  float lo_mm = 0.0F;
  float hi_mm = 0.0F;
  [[nodiscard]] bool has_range() const noexcept { return hi_mm > 0.0F; }
  /// The tolerance below and above the mean, given the one from std (`tol_mm`): out to the
  /// range on that side where it reaches farther.
  [[nodiscard]] float tol_below_mm(float tol_mm) const noexcept {
    return has_range() ? std::max(tol_mm, mean_mm - lo_mm) : tol_mm;
  }
  [[nodiscard]] float tol_above_mm(float tol_mm) const noexcept {
    return has_range() ? std::max(tol_mm, hi_mm - mean_mm) : tol_mm;
  }
};

/// Handedness of four markers: the signed volume (b - a) x (c - a) . (d - a), divided by the
/// three lengths (a number in [-1, 1]), kept its sign in the trial learned from, at least
/// `min_abs` in magnitude. Exchanging a and b flips the sign: a pair that distances alone cannot
/// tell apart (two markers of a wrist bar) is told apart by its mirror image.
struct Chirality {
  MarkerIndex a = 0;
  MarkerIndex b = 0;
  MarkerIndex c = 0;
  MarkerIndex d = 0;
  float min_abs = 0.0F;  // > 0
  std::int8_t sign = 1;  // +1 or -1
};

/// Chirality entries per model.
inline constexpr std::size_t kMaxChiralities = 256;

struct MarkerModel {
  std::size_t marker_count = 0;
  std::array<MarkerName, kMaxMarkers> names{};
  FixedVector<Cluster, kMaxClusters> clusters;
  FixedVector<DistanceConstraint, kMaxConstraints> constraints;
  FixedVector<Chirality, kMaxChiralities> chiralities;
  /// Measurement noise, 1 sigma per coordinate (mm).
  float noise_mm = 1.0F;
  /// Frame rate of the trial the model was learned from (informative; 0 = unknown).
  float rate_hz = 0.0F;
  /// Largest distance between two markers seen in the trial (mm; 0 = unknown). Points much
  /// farther than this from every measured marker cannot be markers.
  float extent_mm = 0.0F;

  /// Appends a marker; names longer than kMaxNameLength are truncated. kFull beyond kMaxMarkers.
  [[nodiscard]] Status add_marker(const char* name) noexcept;
  /// Appends a cluster of n >= 3 distinct markers that are in no other cluster, with their
  /// layout (any frame: it is re-centred). kInvalidArgument / kFull otherwise.
  [[nodiscard]] Status add_cluster(const MarkerIndex* members, const Vec3f* layout_mm,
                                   std::size_t n) noexcept;
  /// Appends a constraint between two distinct markers, mean > 0, std > 0, and optionally
  /// its learned range (0 <= lo <= mean <= hi; both 0 = none).
  [[nodiscard]] Status add_constraint(MarkerIndex a, MarkerIndex b, float mean_mm, float std_mm,
                                      float lo_mm = 0.0F, float hi_mm = 0.0F) noexcept;
  /// Appends a chirality of four distinct markers, 0 < min_abs <= 1, sign +1 or -1.
  [[nodiscard]] Status add_chirality(const Chirality& c) noexcept;
  /// Everything in range and consistent (used after a hand-edited file was loaded).
  [[nodiscard]] Status validate() const noexcept;
  /// Index of a marker by exact name; -1 when absent.
  [[nodiscard]] int find(const char* name) const noexcept;
  /// Cluster index of a marker; -1 when it is in none.
  [[nodiscard]] int cluster_of(std::size_t marker) const noexcept;
  /// A model with markers only: the engine then tracks without identification help.
  [[nodiscard]] bool has_structure() const noexcept {
    return !clusters.empty() || !constraints.empty();
  }
};

}  // namespace core::engine
