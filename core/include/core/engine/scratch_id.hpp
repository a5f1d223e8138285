// ScratchIdentifier: labels anonymous points with model markers from the model's distance
// structure alone (pairwise constraints; rigid clusters of >= 4 known members must also fit
// their reference layout with a proper rotation, which rejects mirror-image labelings).
// Markers in breadth-first order of the constraint graph (each after one of its neighbours);
// each constraint component is labeled greedily (best consistent candidate per marker), a
// component without known markers tries every free point for its first marker and keeps the
// largest (then cheapest) labeling; stopped by a work budget. (A depth-first branch-and-bound
// variant, dfs(), is kept for small problems but not used: it spent the budget in the first
// start's subtree on real data.) With anchors (markers already known this frame) it labels
// candidate points against them; without, it starts from nothing (start-up, total loss). Callers:
// core::engine::Engine; tests. Cost: bounded by `budget` distance checks (+ one 3x3 SVD per rigid
// check); no heap, no exceptions, recursion depth <= kMaxMarkers. Units: mm.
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

inline constexpr std::size_t kMaxBranch = 6;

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
  struct Neighbor {
    MarkerIndex other = 0;
    float mean_mm = 0.0F;
    float tol_mm = 0.0F;
  };
  void dfs(std::size_t depth, int labeled, float cost) noexcept;
  void search() noexcept;
  void greedy(std::size_t d0, std::size_t d1, int* labeled, float* cost) noexcept;
  void undo(std::size_t d0, std::size_t d1) noexcept;
  int best_candidate(std::size_t m, float* r2) noexcept;
  bool rigid_ok(std::size_t marker, const Vec3f& pos) noexcept;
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
  std::array<std::int8_t, kMaxMarkers> member_index_{};

  // Search state.
  std::array<std::uint8_t, kMaxMarkers> order_{};
  std::array<std::uint8_t, kMaxMarkers> fresh_{};
  std::size_t order_size_ = 0;
  std::array<std::uint8_t, kMaxMarkers> anchored_{};
  std::array<Vec3f, kMaxMarkers> anchor_{};
  const Vec3f* pts_ = nullptr;
  std::size_t npts_ = 0;
  bool allow_fresh_ = false;
  std::array<std::int16_t, kMaxMarkers> cur_{};
  std::array<std::int16_t, kMaxMarkers> best_{};
  std::array<std::uint8_t, kMaxPoints> used_{};
  int free_count_ = 0;
  int best_labeled_ = -1;
  float best_cost_ = 0.0F;
  std::uint32_t work_ = 0;
  std::uint32_t budget_ = 0;
  bool stop_ = false;
};

}  // namespace core::engine
