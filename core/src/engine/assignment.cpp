#include "core/engine/assignment.hpp"

#include <algorithm>

namespace core::engine {

bool AssignmentSolver::solve(const float* cost, std::size_t rows, std::size_t cols, float miss_cost,
                             std::int16_t* row_to_col) noexcept {
  rows = std::min(rows, kMaxAssignRows);
  cols = std::min(cols, kMaxAssignCols);
  for (std::size_t r = 0; r < rows; ++r) {
    row_to_col[r] = -1;
  }
  if (rows == 0 || cols == 0) {
    return true;
  }
  if (rows <= kMaxOptimalRows && cols <= kMaxOptimalCols) {
    return solve_optimal(cost, rows, cols, miss_cost, row_to_col);
  }
  solve_greedy(cost, rows, cols, miss_cost, row_to_col);
  return false;
}

// Rectangular Hungarian (rows <= columns): the real columns plus one private "miss" column per
// row, so leaving a row unassigned costs exactly miss_cost and never blocks another row.
bool AssignmentSolver::solve_optimal(const float* cost, std::size_t rows, std::size_t cols,
                                     float miss_cost, std::int16_t* row_to_col) noexcept {
  const int n = static_cast<int>(rows);
  const int m = static_cast<int>(cols + rows);
  const double inf = 1.0e18;
  const double forbidden = 1.0e12;
  auto c = [&](int i, int j) -> double {  // 1-based
    if (j <= static_cast<int>(cols)) {
      const float v =
          cost[static_cast<std::size_t>(i - 1) * cols + static_cast<std::size_t>(j - 1)];
      return v >= kNoEdge ? forbidden : static_cast<double>(v);
    }
    return (j - static_cast<int>(cols)) == i ? static_cast<double>(miss_cost) : forbidden;
  };
  std::fill(u_.begin(), u_.begin() + n + 1, 0.0);
  std::fill(v_.begin(), v_.begin() + m + 1, 0.0);
  std::fill(p_.begin(), p_.begin() + m + 1, 0);
  std::fill(way_.begin(), way_.begin() + m + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p_[0] = i;
    int j0 = 0;
    std::fill(minv_.begin(), minv_.begin() + m + 1, inf);
    std::fill(used_.begin(), used_.begin() + m + 1, false);
    do {
      used_[static_cast<std::size_t>(j0)] = true;
      const int i0 = p_[static_cast<std::size_t>(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        const auto ju = static_cast<std::size_t>(j);
        if (used_[ju]) {
          continue;
        }
        const double cur = c(i0, j) - u_[static_cast<std::size_t>(i0)] - v_[ju];
        if (cur < minv_[ju]) {
          minv_[ju] = cur;
          way_[ju] = j0;
        }
        if (minv_[ju] < delta) {
          delta = minv_[ju];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        const auto ju = static_cast<std::size_t>(j);
        if (used_[ju]) {
          u_[static_cast<std::size_t>(p_[ju])] += delta;
          v_[ju] -= delta;
        } else {
          minv_[ju] -= delta;
        }
      }
      j0 = j1;
    } while (p_[static_cast<std::size_t>(j0)] != 0);
    do {
      const int j1 = way_[static_cast<std::size_t>(j0)];
      p_[static_cast<std::size_t>(j0)] = p_[static_cast<std::size_t>(j1)];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= static_cast<int>(cols); ++j) {
    const int i = p_[static_cast<std::size_t>(j)];
    if (i > 0) {
      const float v =
          cost[static_cast<std::size_t>(i - 1) * cols + static_cast<std::size_t>(j - 1)];
      if (v < kNoEdge) {
        row_to_col[i - 1] = static_cast<std::int16_t>(j - 1);
      }
    }
  }
  return true;
}

void AssignmentSolver::solve_greedy(const float* cost, std::size_t rows, std::size_t cols,
                                    float miss_cost, std::int16_t* row_to_col) noexcept {
  std::size_t n = 0;
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t col = 0; col < cols; ++col) {
      const float v = cost[r * cols + col];
      if (v < kNoEdge && v < miss_cost && n < edges_.size()) {
        edges_[n++] = Edge{v, static_cast<std::uint16_t>(r), static_cast<std::uint16_t>(col)};
      }
    }
  }
  // Heap sort in place: O(E log E) worst case, no allocation (std::sort may not allocate either,
  // but its worst case is what we must bound).
  auto less = [](const Edge& a, const Edge& b) {
    return a.cost < b.cost ||
           (a.cost == b.cost && (a.row < b.row || (a.row == b.row && a.col < b.col)));
  };
  std::make_heap(edges_.begin(), edges_.begin() + static_cast<std::ptrdiff_t>(n), less);
  std::sort_heap(edges_.begin(), edges_.begin() + static_cast<std::ptrdiff_t>(n), less);
  std::fill(col_used_.begin(), col_used_.begin() + static_cast<std::ptrdiff_t>(cols), false);
  for (std::size_t k = 0; k < n; ++k) {
    const Edge& e = edges_[k];
    if (row_to_col[e.row] < 0 && !col_used_[e.col]) {
      row_to_col[e.row] = static_cast<std::int16_t>(e.col);
      col_used_[e.col] = true;
    }
  }
}

}  // namespace core::engine
