// Assignment of markers (rows) to points (columns) inside one connected component of the
// gating graph. Optimal (Hungarian, shortest augmenting paths with potentials) when the
// component has at most kMaxOptimalRows rows and kMaxOptimalCols columns; otherwise greedy
// over the gated edges in ascending cost (documented fallback, docs/ENGINE.md). Every row may
// stay unassigned at cost `miss_cost`; an edge at or above kNoEdge is forbidden.
// Callers: core::engine::Engine (both association passes), tests, benchmarks.
// Cost: optimal O(r^2 (c + r)) <= 32^2 x 96 steps; greedy O(E log E) with E <= r x c edges
// (heap sort in place); no heap, no exceptions. Units: costs are dimensionless (normalised).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace core::engine {

inline constexpr std::size_t kMaxOptimalRows = 32;
inline constexpr std::size_t kMaxOptimalCols = 64;
inline constexpr float kNoEdge = 1.0e9F;

/// Largest dense problem the solver accepts at all (rows x cols of the cost matrix).
inline constexpr std::size_t kMaxAssignRows = 128;
inline constexpr std::size_t kMaxAssignCols = 256;

class AssignmentSolver {
 public:
  /// Solves min sum cost over a dense rows x cols matrix (row-major, stride = cols). row_to_col
  /// receives the column of each row or -1. Returns true when the optimal solver ran, false
  /// when the greedy fallback did. rows <= kMaxAssignRows, cols <= kMaxAssignCols.
  bool solve(const float* cost, std::size_t rows, std::size_t cols, float miss_cost,
             std::int16_t* row_to_col) noexcept;

 private:
  bool solve_optimal(const float* cost, std::size_t rows, std::size_t cols, float miss_cost,
                     std::int16_t* row_to_col) noexcept;
  void solve_greedy(const float* cost, std::size_t rows, std::size_t cols, float miss_cost,
                    std::int16_t* row_to_col) noexcept;

  struct Edge {
    float cost;
    std::uint16_t row;
    std::uint16_t col;
  };
  static constexpr std::size_t kMaxCols = kMaxOptimalCols + kMaxOptimalRows;
  std::array<double, kMaxOptimalRows + 1> u_{};
  std::array<double, kMaxCols + 1> v_{};
  std::array<double, kMaxCols + 1> minv_{};
  std::array<int, kMaxCols + 1> p_{};
  std::array<int, kMaxCols + 1> way_{};
  std::array<bool, kMaxCols + 1> used_{};
  std::array<Edge, kMaxAssignRows * kMaxAssignCols> edges_{};
  std::array<bool, kMaxAssignCols> col_used_{};
};

}  // namespace core::engine
