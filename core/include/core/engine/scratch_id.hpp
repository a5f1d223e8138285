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
// The search is an explicit-stack machine: begin() sets it up on a copy of the points, run()
// advances it by a work quantum and may be called again in later frames until it reports done
// (a search spread over the loop's cycles); identify() is begin() + run() to the end. Pausing
// changes no decision: the labeling is the same however the work is split.
// Callers: core::engine::Engine; tests. Cost: bounded by `budget` distance checks (+ one 3x3 SVD
// per rigid check), run() by its quantum plus one step of the search (at most one narrowing
// and one candidate sort); no heap, no exceptions, no recursion. Units: mm.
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
  /// open (nullptr = every marker): the markers searched; a marker neither anchored nor open
  /// is left out (unlabeled, constrains nothing). With allow_fresh the open markers form the
  /// components, and one without a known neighbour is seeded.
  ScratchResult identify(const Vec3f* anchor_mm, const std::uint8_t* anchored, const Vec3f* points,
                         std::size_t npoints, bool allow_fresh, std::uint32_t budget,
                         std::int16_t* point_of_marker,
                         const std::uint8_t* open = nullptr) noexcept;

  /// Starts a search as identify() does (the points and anchors are copied); nothing is
  /// searched yet. A search already under way is abandoned.
  void begin(const Vec3f* anchor_mm, const std::uint8_t* anchored, const Vec3f* points,
             std::size_t npoints, bool allow_fresh, std::uint32_t budget,
             const std::uint8_t* open = nullptr) noexcept;
  /// Advances the search by about `quantum` distance checks; true when it has finished (then
  /// result() holds the labeling). Without a search under way: true.
  bool run(std::uint32_t quantum) noexcept;
  /// The finished search's labeling (point indices into begin()'s points) and its figures.
  ScratchResult result(std::int16_t* point_of_marker) const noexcept;
  [[nodiscard]] bool busy() const noexcept {
    return stage_ != Stage::kIdle && stage_ != Stage::kDone;
  }
  /// Work spent so far by the search under way (or the last one).
  [[nodiscard]] std::uint32_t work() const noexcept { return work_; }

 private:
  static constexpr std::size_t kWords = (kMaxPoints + 63) / 64;
  using Bits = std::array<std::uint64_t, kWords>;
  struct Neighbor {
    MarkerIndex other = 0;
    float mean_mm = 0.0F;
    float tol_mm = 0.0F;
    float tol_lo_mm = 0.0F;
    float tol_hi_mm = 0.0F;
    /// d's deviation from the mean in tolerances: of its side of the learned range when
    /// `ranged` (where wider than the tolerance from std), else from std.
    [[nodiscard]] float misfit(float d, bool ranged) const noexcept {
      return (d - mean_mm) / (!ranged ? tol_mm : d < mean_mm ? tol_lo_mm : tol_hi_mm);
    }
  };
  struct TrailEntry {
    std::uint8_t marker = 0;
    Bits dom{};
  };
  static constexpr std::size_t kTrail = kMaxMarkers * kMaxNeighbors;
  static constexpr std::int16_t kUnknown = -1;
  static constexpr std::int16_t kAbsent = -2;

  enum class Stage : std::uint8_t { kIdle, kNextComponent, kGreedy, kBranch, kDone };
  enum class Phase : std::uint8_t { kEnter, kLoop, kAfterTry, kAfterAbsent };
  // One level of the depth-first search (what a recursive call would hold).
  struct Frame {
    int labeled = 0;
    float cost = 0.0F;
    std::uint32_t outer_limit = 0;
    std::size_t trail_mark = 0;
    std::int16_t m = -1;
    std::uint16_t nc = 0;
    std::uint16_t tries = 0;
    std::uint16_t k = 0;
    bool seed = false;
    Phase phase = Phase::kEnter;
    std::array<std::int16_t, kMaxPoints> cand{};
    std::array<float, kMaxPoints> cc{};
  };
  static constexpr std::size_t kMaxDepth = kMaxMarkers + 2;

  void push_frame(int labeled, float cost) noexcept;
  // Runs the search of the current component until it ends (true) or the work reaches
  // pause_at_ (false).
  bool step_search() noexcept;
  void start_component_search(std::uint32_t limit) noexcept;
  bool next_component() noexcept;
  void finish_component() noexcept;
  int pick(bool* seed) noexcept;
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
  std::array<Vec3f, kMaxPoints> pts_{};
  std::size_t npts_ = 0;
  bool allow_fresh_ = false;
  bool ranged_ = true;  // the learned ranges count (a search from scratch, not an anchored one)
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

  // The machine.
  Stage stage_ = Stage::kIdle;
  std::array<Frame, kMaxDepth> stack_{};
  std::size_t depth_ = 0;
  std::uint32_t pause_at_ = 0;
  std::uint32_t saved_budget_ = 0;
  std::array<std::uint8_t, kMaxMarkers> done_{};
  std::array<std::uint8_t, kMaxMarkers> queue_{};
  std::size_t comp_size_ = 0;
  int labeled_total_ = 0;
  float cost_total_ = 0.0F;
};

}  // namespace core::engine
