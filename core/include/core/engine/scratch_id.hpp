// ScratchIdentifier: labels anonymous points with model markers from the model's distance
// structure alone: a constraint-satisfaction search. Each marker's domain is a bit set of the
// points; labeling marker m with point p narrows every neighbour's domain to the points whose
// distance to p fits their constraint (forward checking). The next marker is the one with the
// fewest candidates among those with a known neighbour (most constrained first); a marker with no
// candidate left is absent; values are tried cheapest first (squared normalised residuals), then
// "absent". Branch and bound maximises the number of labeled markers, then minimises the cost.
// Rigid clusters of >= 4 known members must fit their reference layout with a proper rotation,
// which rejects mirror-image labelings. Without any known marker (start-up, total loss) every
// point is tried for a seed marker, each seed with its share of the work budget. With anchors
// (markers already known this frame) it labels candidate points against them.
// Callers: core::engine::Engine; tests. Cost: bounded by `budget` distance checks (+ one 3x3 SVD
// per rigid check); no heap, no exceptions, recursion depth <= kMaxMarkers. Units: mm.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "core/engine/marker_model.hpp"
#include "core/fixed_vector.hpp"
#include "core/limits.hpp"
#include "core/status.hpp"
#include "core/types.hpp"

namespace core::engine {

/// Values tried per marker below the seed (the cheapest ones), besides "absent".
inline constexpr std::size_t kMaxBranch = 4;

struct ScratchParams {
  float margin_std = 3.0F;  // tolerance = margin_std x sqrt(std^2 + 2 noise^2) + tol_mm
  float tol_mm = 1.5F;
  float rigid_tol_mm = 10.0F;  // RMS residual allowed for a cluster of >= 4 known members
};

struct ScratchResult {
  int labeled = 0;         // markers given a point
  float cost = 0.0F;       // sum of squared normalised residuals
  std::uint32_t work = 0;  // distance checks spent
  bool budget_exhausted = false;
};

class ScratchIdentifier {
 public:
  /// Builds the adjacency from the model (kept by pointer: the model must outlive this).
  [[nodiscard]] Status configure(const MarkerModel* model, const ScratchParams& params) noexcept;

  /// anchored[m] != 0: marker m's position is anchor_mm[m] and it is not relabeled. points:
  /// the free points. allow_fresh: markers without a known neighbour may take any point
  /// (scratch); otherwise they stay unlabeled. point_of_marker[m] receives the point index or -1.
  ScratchResult identify(const Vec3f* anchor_mm, const std::uint8_t* anchored, const Vec3f* points,
                         std::size_t npoints, bool allow_fresh, std::uint32_t budget,
                         std::int16_t* point_of_marker) noexcept;

 private:
  static constexpr std::size_t kWords = (kMaxPoints + 63) / 64;
  using Bits = std::array<std::uint64_t, kWords>;
  struct Neighbor {
    MarkerIndex other = 0;
    float mean_mm = 0.0F;
    float tol_mm = 0.0F;
  };
  struct TrailEntry {
    std::uint8_t marker = 0;
    Bits dom{};
  };
  static constexpr std::size_t kTrail = kMaxMarkers * kMaxNeighbors;
  static constexpr std::int16_t kUnknown = -1;
  static constexpr std::int16_t kAbsent = -2;

  void dfs(int labeled, float cost) noexcept;
  void try_value(std::size_t m, std::int16_t p, int labeled, float cost) noexcept;
  int pick(bool* seed) noexcept;
  void search_component(std::uint32_t limit) noexcept;
  float residual(std::size_t m, std::size_t p) noexcept;
  bool rigid_ok(std::size_t marker, const Vec3f& pos) noexcept;
  void narrow(std::size_t n, const Neighbor& nb, const Vec3f& at) noexcept;
  [[nodiscard]] int available(std::size_t m) const noexcept;
  [[nodiscard]] bool known(std::size_t m) const noexcept {
    return anchored_[m] != 0 || cur_[m] >= 0;
  }
  [[nodiscard]] Vec3f pos_of(std::size_t m) const noexcept {
    return anchored_[m] != 0 ? anchor_[m] : pts_[static_cast<std::size_t>(cur_[m])];
  }

  const MarkerModel* model_ = nullptr;
  ScratchParams params_{};
  std::array<FixedVector<Neighbor, kMaxNeighbors>, kMaxMarkers> adj_{};
  std::array<std::int8_t, kMaxMarkers> cluster_of_{};

  // Search state.
  std::size_t n_ = 0;
  std::array<std::uint8_t, kMaxMarkers> anchored_{};
  std::array<Vec3f, kMaxMarkers> anchor_{};
  const Vec3f* pts_ = nullptr;
  std::size_t npts_ = 0;
  bool allow_fresh_ = false;
  std::array<std::int16_t, kMaxMarkers> cur_{};
  std::array<std::int16_t, kMaxMarkers> best_{};
  std::array<std::int16_t, kMaxMarkers> final_{};
  std::array<std::uint8_t, kMaxMarkers> in_comp_{};  // markers of the component searched
  std::array<std::uint8_t, kMaxMarkers> nknown_{};   // known neighbours of each marker
  std::array<Bits, kMaxMarkers> dom_{};
  Bits used_{};
  std::array<TrailEntry, kTrail> trail_{};
  std::size_t trail_size_ = 0;
  int best_labeled_ = -1;
  float best_cost_ = 0.0F;
  std::uint32_t work_ = 0;
  std::uint32_t budget_ = 0;
  std::uint32_t limit_ = 0;  // work limit of the current seed's subtree
  int full_ = 0;             // the most markers a labeling can have
  bool greedy_ = false;
  std::size_t max_branch_ = kMaxBranch;
};

}  // namespace core::engine
